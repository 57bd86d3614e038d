// Runs every browser test against one real wrmr server (started here on a free port with a
// temporary data folder) in one headless Chromium; `node run.mjs [TEXT]` runs the tests whose
// name contains TEXT. Prints one line per test and `N passed, N failed` last; exits 1 on a
// failure. A failing test leaves a screenshot in the temporary folder it names.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { freePort, startServer, launchBrowser, browserAvailable } from './harness.mjs';
import { tests as clientTests } from './client.test.mjs';
import { tests as storageTests } from './storage.test.mjs';
import { tests as modesTests } from './modes.test.mjs';
import { tests as adaptTests } from './adapt.test.mjs';
import { tests as deliveryTests } from './delivery.test.mjs';
import { tests as accountsTests } from './accounts.test.mjs';
import { tests as activityTests } from './activity.test.mjs';
import { tests as headersTests } from './headers.test.mjs';

const TEST_TIMEOUT_MS = 240_000;
const filter = process.argv[2] ?? '';
const selected = [...clientTests, ...storageTests, ...modesTests, ...adaptTests, ...deliveryTests, ...accountsTests, ...activityTests, ...headersTests].filter(([name]) => name.includes(filter));

function withTimeout(promise, ms, what) {
  let timer;
  const timeout = new Promise((_, reject) => { timer = setTimeout(() => reject(new Error(`${what} took over ${ms / 1000} s`)), ms); });
  return Promise.race([promise, timeout]).finally(() => clearTimeout(timer));
}

async function main() {
  if (!selected.length) {
    console.log(`no test name contains "${filter}"`);
    console.log('0 passed, 1 failed');
    return 1;
  }
  if (!browserAvailable()) {
    console.log('chromium is not installed at /usr/bin/chromium (apt-get install chromium)');
    console.log(`0 passed, ${selected.length} failed`);
    return 1;
  }
  const work = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-browser-'));
  const data = path.join(work, 'data');
  fs.mkdirSync(data);
  const port = await freePort();
  let server = await startServer({ port, data });
  const browser = await launchBrowser();
  const context = {
    browser,
    url: server.url,
    async restartServer() {
      await server.stop();
      server = await startServer({ port, data });
    },
  };
  let passed = 0;
  let failed = 0;
  try {
    for (const [name, test] of selected) {
      const started = Date.now();
      try {
        const page = await withTimeout(test(context), TEST_TIMEOUT_MS, name);
        if (page.errors.length) throw new Error(`errors in the page: ${page.errors.join('; ')}`);
        passed += 1;
        console.log(`ok   ${name} (${((Date.now() - started) / 1000).toFixed(1)} s)`);
      } catch (error) {
        failed += 1;
        console.log(`FAIL ${name}: ${error.message}`);
        const pages = browser.contexts().flatMap((c) => c.pages());
        if (pages.length) {
          const shot = path.join(work, `${name.replace(/\W+/g, '_')}.png`);
          await pages.at(-1).screenshot({ path: shot }).catch(() => {});
          console.log(`     screenshot: ${shot}`);
        }
        console.log(`     server log (last lines):\n${server.log().split('\n').slice(-15).join('\n')}`);
      } finally {
        for (const c of browser.contexts()) await c.close();
      }
    }
  } finally {
    await browser.close();
    await server.stop();
    if (!failed) fs.rmSync(work, { recursive: true, force: true });
  }
  console.log(`${passed} passed, ${failed} failed`);
  return failed ? 1 : 0;
}

process.exitCode = await main().catch((error) => {
  console.log(`the tests could not run: ${error.stack ?? error}`);
  console.log(`0 passed, ${selected.length} failed`);
  return 1;
});
