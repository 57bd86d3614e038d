// Browser test of the Content-Security-Policy the server sends: the page and the converter
// load and work under it (the model drawn by the server and by the client mesher, whose worker
// imports the model's compiled JavaScript from a blob: URL) with no violation reported.
import { openPage, waitForMesh, assert } from './harness.mjs';

/** Records every CSP violation of the page in `window.cspViolations`, from its first script on. */
function recordViolations() {
  document.addEventListener('securitypolicyviolation', (e) => {
    (window.cspViolations ??= []).push(`${e.violatedDirective} ${e.blockedURI}`);
  });
}

/** The console messages of `page` from now on that tell of a refusal by the policy. */
function watchConsole(page) {
  const seen = [];
  page.on('console', (message) => {
    if (/Content Security Policy|Refused to/i.test(message.text())) seen.push(message.text());
  });
  return seen;
}

export const tests = [
  ['the page and the converter run under the Content-Security-Policy', async ({ browser, url }) => {
    const csp = (await fetch(`${url}/`)).headers.get('content-security-policy') ?? '';
    assert(csp.includes("script-src 'self'") && csp.includes("frame-ancestors 'none'"), `no strict policy: ${csp}`);
    for (const mode of ['server-mesh', 'client-mesh']) {
      const page = await openPage(browser, url, { hash: '#new', mode, init: recordViolations });
      const seen = watchConsole(page);
      await waitForMesh(page, 16);
      const violations = await page.evaluate(() => window.cspViolations ?? []);
      assert(violations.length === 0, `${mode}: CSP violations: ${violations.join('; ')}`);
      assert(!seen.some((s) => /Content Security Policy|Refused to/i.test(s)), `${mode}: ${seen.join('; ')}`);
      assert(page.errors.length === 0, `${mode}: page errors: ${page.errors.join('; ')}`);
      await page.context().close();
    }
    const converter = await openPage(browser, url, { hash: 'convert.html', init: recordViolations });
    await converter.waitForLoadState('networkidle');
    const violations = await converter.evaluate(() => window.cspViolations ?? []);
    assert(violations.length === 0, `convert.html: CSP violations: ${violations.join('; ')}`);
    assert(converter.errors.length === 0, `convert.html: page errors: ${converter.errors.join('; ')}`);
    return converter;
  }],
];
