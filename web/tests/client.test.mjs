// Browser tests of the page against one running server: it loads, an example renders, an edit
// changes the picture, a syntax error is marked at its line, a slider changes the mesh, the
// cross-section shows the inside, exports download, models go to files and back, meshes
// import, a reload keeps the work, a phone-sized screen is usable, and a browser without WebGL
// still edits and compiles.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {
  launchBrowser, openPage, waitForMesh, waitForCompile, setSource, triangles, canvasPixels, centreCoverage,
  pixelDifference, assert,
} from './harness.mjs';

export const ball = (radius) => `-- a test ball, red at the surface and blue at the centre
-- @param a[1] radius 2..9 = ${radius}  (radius)
ball(x[3], a[1], s[3])
{
  array c[3];
  c = [0, 0, 0];
  r = sqrt(x[1]*x[1] + x[2]*x[2] + x[3]*x[3]) / a[1];
  s[1] = min(r, 1); s[2] = 0.2; s[3] = max(1 - r, 0);
  ball = hfSphere(x, c, a[1]);
}
`;

const meshCount = async (page) => Number((await page.locator('#st-mesh').getAttribute('data-count')) ?? 0);

/** Waits for a new mesh (after `count` were shown) of at least `resolution`, with the pipeline at rest. */
async function nextMesh(page, count, resolution) {
  await page.waitForFunction(([c]) => Number(document.getElementById('st-mesh').dataset.count ?? 0) > c, [count], { timeout: 120_000 });
  await waitForMesh(page, resolution);
}

/** Opens a blank page and puts `source` in the editor; resolves once its idle mesh is on screen. */
async function pageWithModel(browser, url, source, options) {
  const page = await openPage(browser, url, { hash: '#new', ...options });
  await waitForMesh(page, 160);
  const count = await meshCount(page);
  await setSource(page, source);
  await nextMesh(page, count, 160);
  return page;
}

export const tests = [
  ['the page loads with the editor, the viewer and the examples', async ({ browser, url }) => {
    const page = await openPage(browser, url);
    await page.locator('.cm-editor').waitFor();
    await page.locator('#viewer canvas').waitFor();
    const examples = await (await fetch(`${url}/api/examples`)).json();
    await page.waitForFunction((n) => document.querySelectorAll('#examples li').length === n, examples.examples.length);
    assert(examples.examples.length > 0, 'the server lists no examples');
    assert((await page.title()).includes('wrmr'), `title: ${await page.title()}`);
    const webgl = await page.evaluate(() => !!document.querySelector('#viewer canvas').getContext('webgl2'));
    assert(webgl, 'the viewer has no WebGL 2 context');
    return page;
  }],

  ['an example renders: the centre of the view is drawn', async ({ browser, url }) => {
    const page = await openPage(browser, url, { hash: '#example=rabbit.hf' });
    await waitForMesh(page, 96);
    assert((await page.locator('#doc-name').innerText()) === 'rabbit', 'the example is not the open document');
    assert((await triangles(page)) > 1000, `only ${await triangles(page)} triangles`);
    const coverage = centreCoverage(await canvasPixels(page));
    assert(coverage > 0.3, `only ${(coverage * 100).toFixed(0)}% of the centre is drawn`);
    return page;
  }],

  ['editing the model changes the picture, and the camera stays', async ({ browser, url }) => {
    const page = await pageWithModel(browser, url, ball(3));
    const before = await canvasPixels(page);
    const count = await meshCount(page);
    // a user's edit: change the default radius in the @param line from 3 to 7
    await page.locator('.cm-line', { hasText: '@param' }).click();
    await page.keyboard.press('End');
    for (let i = 0; i < '  (radius)'.length; i++) await page.keyboard.press('ArrowLeft');
    await page.keyboard.press('Backspace');
    await page.keyboard.type('7');
    await nextMesh(page, count, 160);
    const after = await canvasPixels(page);
    const difference = pixelDifference(before, after);
    assert(difference > 10, `the picture hardly changed (mean difference ${difference.toFixed(1)})`);
    // the camera was not refitted: a bigger ball covers more of the view
    assert(centreCoverage(after) > centreCoverage(before) + 0.2, `coverage ${centreCoverage(before)} -> ${centreCoverage(after)}`);
    return page;
  }],

  ['a syntax error is marked at its line with the compiler message', async ({ browser, url }) => {
    const source = 'ball(x[3], a[1])\n{\n  array c[3];\n  -- the next line has a missing comma\n  c = [0, 0 0];\n  ball = hfSphere(x, c, 4);\n}\n';
    const expected = await (await fetch(`${url}/api/compile`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ source }) })).json();
    const error = expected.diagnostics.find((d) => d.severity === 'error');
    assert(!expected.ok && error?.line === 5, `the server does not report the error on line 5: ${JSON.stringify(expected.diagnostics)}`);

    const page = await openPage(browser, url, { hash: '#new' });
    await waitForMesh(page, 96);
    await setSource(page, source);
    await waitForCompile(page, 'error');
    // the gutter marker sits on line 5
    const marker = page.locator('.cm-lint-marker-error').first();
    await marker.waitFor();
    const lineNumber = page.locator('.cm-lineNumbers .cm-gutterElement', { hasText: /^5$/ });
    const [m, l] = [await marker.boundingBox(), await lineNumber.boundingBox()];
    assert(Math.abs(m.y + m.height / 2 - (l.y + l.height / 2)) < l.height / 2, `the marker is at y=${m.y}, line 5 at y=${l.y}`);
    // the range is underlined in line 5 and nowhere else
    const marked = await page.locator('.cm-line').evaluateAll((lines) => lines.map((line, i) => (line.querySelector('.cm-lintRange-error') ? i + 1 : 0)).filter(Boolean));
    assert(marked.length === 1 && marked[0] === 5, `lines with an error range: ${marked}`);
    // hovering the marker shows the message; the problems list has it too, and jumps there
    await marker.hover();
    const tooltip = page.locator('.cm-tooltip-lint');
    await tooltip.waitFor();
    assert((await tooltip.innerText()).includes(error.message), `tooltip: ${await tooltip.innerText()}`);
    const problem = page.locator('#problems li.error').first();
    assert((await problem.getAttribute('data-line')) === '5', 'the problems list does not point at line 5');
    assert((await problem.innerText()).includes(error.message), `problem: ${await problem.innerText()}`);
    await problem.click();
    const cursorLine = await page.locator('.cm-activeLine').evaluate((line) => [...line.parentNode.children].filter((c) => c.classList.contains('cm-line')).indexOf(line) + 1);
    assert(cursorLine === 5, `clicking the problem put the cursor on line ${cursorLine}`);
    assert((await page.locator('#st-compile').innerText()).includes('error'), 'the status line does not say error');
    return page;
  }],

  ['a parameter slider changes the mesh', async ({ browser, url }) => {
    const page = await pageWithModel(browser, url, ball(3));
    const slider = page.locator('#param-1');
    assert((await slider.inputValue()) === '3', `the slider starts at ${await slider.inputValue()}`);
    const [before, pixelsBefore, count] = [await triangles(page), await canvasPixels(page), await meshCount(page)];
    await slider.focus();
    await page.keyboard.press('End'); // to the maximum, 9
    await nextMesh(page, count, 160);
    const after = await triangles(page);
    assert(after > before * 2, `triangles ${before} -> ${after}`);
    assert(pixelDifference(pixelsBefore, await canvasPixels(page)) > 10, 'the picture did not change');
    assert((await page.locator('#param-list .value').inputValue()).startsWith('9'), 'the value shown is not 9');
    return page;
  }],

  ['the cross-section shows the inside with its colours', async ({ browser, url }) => {
    const page = await pageWithModel(browser, url, ball(6));
    const centre = async () => {
      const pixels = await canvasPixels(page);
      const i = 4 * (24 * 64 + 32);
      return pixels.slice(i, i + 4);
    };
    const [r0, , b0] = await centre();
    assert(r0 > b0, `the surface should look red, the centre pixel is ${await centre()}`);
    const slices = Number((await page.locator('#st-mesh').getAttribute('data-slices')) ?? 0);
    await page.locator('[data-axis="z"]').click();
    await page.waitForFunction((n) => Number(document.getElementById('st-mesh').dataset.slices ?? 0) > n, slices, { timeout: 60_000 });
    await waitForMesh(page, 96);
    const [r, , b, a] = await centre();
    assert(a > 200 && b > r, `the cut face at the centre should be blue (the inside), it is ${[r, b, a]}`);
    return page;
  }],

  ['every export format downloads', async ({ browser, url }) => {
    const page = await pageWithModel(browser, url, ball(4));
    const checks = {
      obj: (bytes) => /^v /m.test(bytes.toString('latin1')) && /^f /m.test(bytes.toString('latin1')),
      'stl-ascii': (bytes) => bytes.toString('latin1').startsWith('solid'),
      stl: (bytes) => bytes.length === 84 + 50 * bytes.readUInt32LE(80),
      ply: (bytes) => bytes.toString('latin1').startsWith('ply'),
      glb: (bytes) => bytes.toString('latin1', 0, 4) === 'glTF',
      x3d: (bytes) => bytes.toString('latin1').includes('<X3D'),
    };
    for (const [format, check] of Object.entries(checks)) {
      await page.locator('#act-export').click();
      await page.locator('#export-resolution').selectOption('64');
      const [download] = await Promise.all([page.waitForEvent('download'), page.locator(`[data-format="${format}"]`).click()]);
      const bytes = fs.readFileSync(await download.path());
      assert(check(bytes), `the ${format} download (${download.suggestedFilename()}, ${bytes.length} bytes) is not a ${format} file`);
      assert(download.suggestedFilename().startsWith('untitled.'), `file name ${download.suggestedFilename()}`);
    }
    return page;
  }],

  ['a model goes to a .hf file and back, and exported meshes can be viewed', async ({ browser, url }) => {
    const page = await pageWithModel(browser, url, ball(4));
    const menu = async (item) => {
      await page.locator('#act-file').click();
      await page.locator(item).click();
    };
    const [hf] = await Promise.all([page.waitForEvent('download'), menu('#act-download-hf')]);
    assert(fs.readFileSync(await hf.path(), 'utf8') === ball(4), 'the downloaded .hf is not the editor text');

    const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-files-'));
    fs.writeFileSync(path.join(dir, 'bigger.hf'), ball(7));
    const count = await meshCount(page);
    const [hfChooser] = await Promise.all([page.waitForEvent('filechooser'), menu('#act-open-hf')]);
    await hfChooser.setFiles(path.join(dir, 'bigger.hf'));
    await page.locator('#dialog-ok', { hasText: 'Discard' }).click(); // the typed model was never saved
    await nextMesh(page, count, 96);
    assert((await page.locator('#doc-name').innerText()) === 'bigger', 'the opened file is not the document');
    assert((await page.locator('.cm-content').innerText()).includes('radius 2..9 = 7'), 'the editor does not show the file');

    await page.locator('#act-export').click();
    await page.locator('#export-resolution').selectOption('64');
    const [stl] = await Promise.all([page.waitForEvent('download'), page.locator('[data-format="stl"]').click()]);
    await page.locator('#act-export').click();
    const [obj] = await Promise.all([page.waitForEvent('download'), page.locator('[data-format="obj"]').click()]);
    const stlTriangles = fs.readFileSync(await stl.path()).readUInt32LE(80);
    for (const download of [stl, obj]) {
      const file = path.join(dir, download.suggestedFilename());
      await download.saveAs(file);
      const [chooser] = await Promise.all([page.waitForEvent('filechooser'), menu('#act-import-mesh')]);
      await chooser.setFiles(file);
      await page.locator('#st-compile', { hasText: `Viewing ${download.suggestedFilename()}` }).waitFor();
      const shown = Number((await page.locator('#st-mesh').innerText()).replace(/\D/g, ''));
      assert(shown === stlTriangles, `the viewer shows ${shown} triangles of ${download.suggestedFilename()}, the mesh has ${stlTriangles}`);
      assert(centreCoverage(await canvasPixels(page)) > 0.3, `the imported ${download.suggestedFilename()} is not drawn`);
    }
    fs.rmSync(dir, { recursive: true, force: true });
    return page;
  }],

  ['a reload reopens the model being edited, unsaved changes included', async ({ browser, url }) => {
    const page = await pageWithModel(browser, url, ball(5));
    await page.reload();
    await waitForMesh(page, 96);
    assert((await page.locator('.cm-content').innerText()).includes('radius 2..9 = 5'), 'the edited text is gone');
    assert(await page.locator('#doc-dirty').isVisible(), 'the changes are not marked as unsaved');
    assert(!page.url().includes('#'), `the link stays in the address: ${page.url()}`);
    return page;
  }],

  ['a phone-sized screen shows the viewer, the editor and the actions', async ({ browser, url }) => {
    const page = await openPage(browser, url, {
      hash: '#example=toy_car.hf', viewport: { width: 390, height: 844 }, deviceScaleFactor: 2, isMobile: true, hasTouch: true,
    });
    await waitForMesh(page, 96);
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert(overflow <= 0, `the page is ${overflow}px wider than the screen`);
    for (const selector of ['#viewer canvas', '.cm-editor', '#act-save', '#st-compile']) {
      const box = await page.locator(selector).boundingBox();
      assert(box && box.width > 40 && box.height > 10 && box.x >= 0 && box.x + box.width <= 391 && box.y + box.height <= 845, `${selector} is not on screen: ${JSON.stringify(box)}`);
    }
    const canvas = await page.locator('#viewer canvas').boundingBox();
    assert(canvas.height > 250, `the viewer is only ${canvas.height}px high`);
    assert(centreCoverage(await canvasPixels(page)) > 0.15, 'the model is not drawn');
    return page;
  }],

  ['without WebGL the page says so, and editing and compiling still work', async ({ url }) => {
    const browser = await launchBrowser(['--disable-webgl', '--disable-3d-apis']);
    try {
      const page = await openPage(browser, url, { hash: '#new' });
      await waitForCompile(page, 'ok');
      assert((await page.locator('#viewer-note').innerText()).includes('WebGL'), 'no word about WebGL');
      await setSource(page, 'ball(x[3], a[1])\n{\n  ball = 1 - x[1] x[2];\n}\n');
      await waitForCompile(page, 'error');
      await page.locator('.cm-lint-marker-error').waitFor();
      return { errors: page.errors };
    } finally {
      await browser.close();
    }
  }],
];
