// Browser tests of the JavaScript and GLSL back ends in the client: the converter page and its
// download (the client mesher itself is tested in Node: mesher.test.mjs), the client-mesh and
// client-raymarch display modes against the server mesh's silhouette, the camera across
// mode switches, sliders that only set uniforms, and broken models in every mode. Images are
// small (SwiftShader draws in software).
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { openPage, waitForMesh, waitForCompile, setSource, canvasPixels, centreCoverage, pixelDifference, assert } from './harness.mjs';
import { ball } from './client.test.mjs';

const SMALL = { width: 560, height: 420 };
const MODES = ['server-mesh', 'client-mesh', 'client-raymarch'];

/** hfSphere's field and the test ball's colours at x, by hand (client.test.mjs's `ball`). */
function ballAt(x, radius) {
  const r = Math.hypot(...x) / radius;
  return { f: radius * radius - (x[0] ** 2 + x[1] ** 2 + x[2] ** 2), s: [Math.min(r, 1), 0.2, Math.max(1 - r, 0)] };
}

/** Which of the 64x48 pixels are drawn (not background). */
const silhouette = (pixels) => Array.from({ length: pixels.length / 4 }, (_, i) => pixels[4 * i + 3] > 128);

/** Pixels drawn in one silhouette and not the other, over the pixels drawn in the first. */
function mismatch(a, b) {
  let differ = 0;
  let drawn = 0;
  for (let i = 0; i < a.length; i++) {
    if (a[i] !== b[i]) differ += 1;
    if (a[i]) drawn += 1;
  }
  return differ / Math.max(drawn, 1);
}

/** The mean RGB of `pixels` over the pixels opaque in every one of `images` (the solid's
 * inside, without its antialiased outline). */
function meanColour(pixels, images) {
  const sum = [0, 0, 0];
  let count = 0;
  for (let i = 0; i < pixels.length; i += 4) {
    if (!images.every((image) => image[i + 3] === 255)) continue;
    for (let k = 0; k < 3; k++) sum[k] += pixels[i + k];
    count += 1;
  }
  assert(count > 200, `only ${count} pixels are solid in both pictures`);
  return sum.map((v) => v / count);
}

/** The mean absolute difference per channel of two pictures where both are opaque. */
function solidDifference(a, b) {
  let sum = 0;
  let count = 0;
  for (let i = 0; i < a.length; i += 4) {
    if (a[i + 3] !== 255 || b[i + 3] !== 255) continue;
    for (let k = 0; k < 3; k++) sum += Math.abs(a[i + k] - b[i + k]);
    count += 3;
  }
  return sum / Math.max(count, 1);
}

async function convert(url, source, to) {
  const response = await fetch(`${url}/api/convert`, { method: 'POST', body: JSON.stringify({ source, to }) });
  const text = await response.text();
  assert(response.ok, `convert: ${response.status} ${text}`);
  return text;
}

/** The main page on `hash` with the axes off, the server's idle mesh on screen. */
async function quietPage(browser, url, hash) {
  const page = await openPage(browser, url, { hash, viewport: SMALL });
  await waitForMesh(page, 160);
  await page.click('#toggle-axes');
  await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
  return page;
}

/** Types `source` over the model and waits for its server mesh of 96 or finer. */
async function typeModel(page, source) {
  const before = await page.evaluate(() => Number(document.body.dataset.compiles ?? 0));
  await setSource(page, source);
  // Wait for this text's compile: a mesh counted before it may be the last model's idle
  // refinement landing late, and a mode switched to then would show the old model.
  await page.waitForFunction((c) => Number(document.body.dataset.compiles ?? 0) > c, before, { timeout: 60_000 });
  await waitForMesh(page, 96);
}

/** Switches mode with the control and waits until the mode has drawn the model. */
async function switchTo(page, mode) {
  const before = await page.evaluate(() => ({
    count: Number(document.getElementById('st-mesh').dataset.count ?? 0),
    shaders: Number(document.getElementById('viewer').dataset.shaders ?? 0),
  }));
  await page.click(`[data-mode="${mode}"]`);
  const current = await page.locator('#display-modes').getAttribute('data-current');
  assert(current === mode, `the control shows ${current}, not ${mode}`);
  if (mode === 'client-raymarch') {
    await page.waitForFunction((n) => Number(document.getElementById('viewer').dataset.shaders ?? 0) > n || document.getElementById('st-mesh').textContent.startsWith('Ray-marched'), before.shaders, { timeout: 60_000 });
  } else {
    await page.waitForFunction((n) => Number(document.getElementById('st-mesh').dataset.count ?? 0) > n, before.count, { timeout: 60_000 });
  }
  await page.waitForFunction(() => document.body.dataset.busy === 'false', null, { timeout: 60_000, polling: 100 });
  await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
}

export const tests = [
  ['the converter page converts an example, and its download is a module that evaluates', async ({ browser, url }) => {
    const page = await openPage(browser, url, { hash: 'convert.html#example=rabbit.hf', viewport: SMALL });
    await page.waitForFunction(() => document.body.dataset.converted === 'true' && document.body.dataset.busy === 'false');
    const js = await page.locator('#cv-output').innerText();
    assert(js.includes('export function evaluate(') && js.includes('export function evaluateBatch('), 'the output is not the module');
    // GLSL, then back
    await page.click('[data-to="glsl"]');
    await page.waitForFunction(() => document.getElementById('cv-output').textContent.includes('void main()') && document.body.dataset.busy === 'false');
    await page.click('[data-to="js"]');
    // a model with values known by hand, typed in
    await setSource(page, ball(4));
    await page.waitForFunction(() => document.getElementById('cv-output').textContent.includes('object `ball`') && document.body.dataset.busy === 'false');
    const readable = (await page.locator('#cv-output').innerText()).length;
    await page.check('#cv-compact');
    await page.waitForFunction((n) => document.getElementById('cv-output').textContent.length < n && document.body.dataset.busy === 'false', readable);
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#cv-download')]);
    assert(download.suggestedFilename().endsWith('.mjs'), `the file is ${download.suggestedFilename()}`);
    const code = fs.readFileSync(await download.path(), 'utf8');
    const points = [[1, 2, 2], [0, 0, 0], [3.5, -1, 0.25], [6, 0, 0]];
    // The downloaded module, imported as a user's program would (Node; the page's CSP rightly
    // forbids importing a blob: module into the page itself).
    const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-convert-'));
    const file = path.join(dir, 'model.mjs');
    fs.writeFileSync(file, code);
    const model = await import(pathToFileURL(file).href);
    fs.rmSync(dir, { recursive: true, force: true });
    const values = points.map((x) => model.evaluate(x, [4]));
    points.forEach((x, i) => {
      const expected = ballAt(x, 4);
      assert(Math.abs(values[i].f - expected.f) < 1e-9, `f at ${x}: ${values[i].f}, not ${expected.f}`);
      expected.s.forEach((v, k) => assert(Math.abs(values[i].s[k] - v) < 1e-9, `s[${k + 1}] at ${x}: ${values[i].s[k]}, not ${v}`));
    });
    // a broken model: its problem listed and marked, the old code kept but shown as stale
    await page.locator('.cm-content').click();
    await page.keyboard.press('ControlOrMeta+End');
    await page.keyboard.type('oops');
    await page.waitForFunction(() => document.body.dataset.converted === 'false' && document.body.dataset.busy === 'false');
    assert(await page.locator('#problems li.error').count() > 0, 'no problem is listed');
    assert(await page.locator('.cm-lint-marker-error').count() > 0, 'no error is marked in the editor');
    assert(await page.locator('#cv-output.stale').count() === 1, 'the stale code is not marked');
    assert((await page.locator('#cv-status').innerText()).includes('does not compile'), await page.locator('#cv-status').innerText());
    return page;
  }],

  ['client-mesh draws the silhouette the server mesh draws', async ({ browser, url }) => {
    const page = await quietPage(browser, url, '#example=csg_colours.hf');
    const server = await canvasPixels(page);
    await switchTo(page, 'client-mesh');
    await page.waitForFunction(() => Number(document.getElementById('st-mesh').dataset.resolution) === 128 && document.body.dataset.busy === 'false', null, { timeout: 60_000 });
    await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
    const client = await canvasPixels(page);
    const off = mismatch(silhouette(server), silhouette(client));
    assert(centreCoverage(client) > 0.2, `the client mesh covers ${centreCoverage(client)} of the centre`);
    assert(off < 0.03, `${(off * 100).toFixed(1)}% of the silhouette differs`);
    // the same colours: the pictures differ little where both are drawn
    const difference = pixelDifference(server, client);
    assert(difference < 6, `the pictures differ by ${difference.toFixed(1)} per channel`);
    return page;
  }],

  ['client-raymarch draws the silhouette and the colours the server mesh draws', async ({ browser, url }) => {
    const page = await quietPage(browser, url, '#example=csg_colours.hf');
    const server = await canvasPixels(page);
    await switchTo(page, 'client-raymarch');
    const traced = await canvasPixels(page);
    const off = mismatch(silhouette(server), silhouette(traced));
    assert(centreCoverage(traced) > 0.2, `the ray march covers ${centreCoverage(traced)} of the centre`);
    assert(off < 0.03, `${(off * 100).toFixed(1)}% of the silhouette differs`);
    // The same sRGB encoding and lighting, over the pixels solid in both: the mean colour
    // within 3 of 255 per channel, and pixel by pixel within 5 on average (the linear shading
    // this replaced was 4 to 7 darker on average and 12 off pixel by pixel; now under 2 and 2.6).
    const solid = [server, traced];
    const [meshed, marched] = solid.map((pixels) => meanColour(pixels, solid));
    for (let k = 0; k < 3; k++) {
      assert(Math.abs(meshed[k] - marched[k]) < 3, `mean colour ${marched.map(Math.round)} ray-marched, ${meshed.map(Math.round)} meshed`);
    }
    const apart = solidDifference(server, traced);
    assert(apart < 5, `the solid's pixels differ by ${apart.toFixed(1)} per channel`);
    return page;
  }],

  ['switching display modes keeps the camera', async ({ browser, url }) => {
    const page = await quietPage(browser, url, '#example=csg_colours.hf');
    const box = await page.locator('#viewer canvas').boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width / 2 + 80, box.y + box.height / 2 + 30, { steps: 5 });
    await page.mouse.up();
    await page.waitForTimeout(800); // the orbit's damping glides to rest
    const camera = () => page.evaluate(async () => {
      const { viewer } = await import('/js/main.js');
      return { position: viewer.camera.position.toArray(), target: viewer.controls.target.toArray() };
    });
    const start = await camera();
    assert(Math.hypot(...start.position.map((v, k) => v - [26, -34, 20][k])) > 1, 'the drag did not move the camera');
    for (const mode of ['client-mesh', 'client-raymarch', 'server-mesh']) {
      await switchTo(page, mode);
      const now = await camera();
      const moved = Math.hypot(...now.position.map((v, k) => v - start.position[k]), ...now.target.map((v, k) => v - start.target[k]));
      assert(moved < 1e-9, `the camera moved by ${moved} on switching to ${mode}`);
    }
    // The mode chosen is the one a reload starts in.
    await switchTo(page, 'client-raymarch');
    await page.reload();
    await page.waitForFunction(() => document.getElementById('st-mesh').textContent.startsWith('Ray-marched') && document.body.dataset.busy === 'false', null, { timeout: 60_000 });
    const current = await page.locator('#display-modes').getAttribute('data-current');
    assert(current === 'client-raymarch', `after a reload the mode is ${current}`);
    return page;
  }],

  ['a slider in ray-marching mode changes the picture without compiling a shader', async ({ browser, url }) => {
    const page = await openPage(browser, url, { hash: '#new', viewport: SMALL });
    await page.evaluate(() => {
      window.links = 0;
      const link = WebGL2RenderingContext.prototype.linkProgram;
      WebGL2RenderingContext.prototype.linkProgram = function counted(...args) { window.links += 1; return link.apply(this, args); };
    });
    await waitForMesh(page, 96);
    await page.click('#toggle-axes');
    await typeModel(page, ball(3));
    await switchTo(page, 'client-raymarch');
    const before = await canvasPixels(page);
    const state = () => page.evaluate(() => ({ links: window.links, shaders: document.getElementById('viewer').dataset.shaders, frames: Number(document.getElementById('viewer').dataset.frames) }));
    const was = await state();
    await page.click('#params-fold'); // folded on a screen this narrow
    await page.locator('#param-1').focus();
    await page.keyboard.press('End'); // to the maximum, 9
    await page.waitForFunction((n) => Number(document.getElementById('viewer').dataset.frames) > n && document.body.dataset.busy === 'false', was.frames);
    await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
    const after = await canvasPixels(page);
    const now = await state();
    assert(now.links === was.links && now.shaders === was.shaders, `a shader was compiled: ${JSON.stringify([was, now])}`);
    const grown = centreCoverage(after) - centreCoverage(before);
    assert(grown > 0.1, `the radius 3 to 9 grew the centre's coverage by only ${grown.toFixed(2)}`);
    assert(pixelDifference(before, after) > 10, 'the picture hardly changed');
    return page;
  }],

  ['a broken model shows its error in every display mode', async ({ browser, url }) => {
    const page = await openPage(browser, url, { hash: '#new', viewport: SMALL });
    await waitForMesh(page, 96);
    await typeModel(page, ball(3));
    for (const [i, mode] of MODES.entries()) {
      if (i) await switchTo(page, mode);
      await setSource(page, `${ball(3 + i)}oops(`);
      await waitForCompile(page, 'error');
      assert(await page.locator('#problems li.error').count() > 0, `${mode}: no problem is listed`);
      assert(await page.locator('.cm-lint-marker-error').count() > 0, `${mode}: no error is marked`);
      const note = page.locator('#viewer-note');
      assert(await note.isVisible() && (await note.innerText()).includes('does not compile'), `${mode}: the viewer does not say the model is broken`);
      await setSource(page, ball(3 + i));
      await waitForCompile(page, 'ok');
    }
    // A model that compiles but the shader refuses (too heavy to bound) says why in ray marching.
    const heavy = 'heavy(x[3], a[1])\n{\n  r = 0;\n  i = 0;\n  while i < 9000 loop\n    r = r + sin(x[1] * i + x[2]);\n    i = i + 1;\n  endloop;\n  heavy = r;\n}\n';
    await setSource(page, heavy);
    await page.waitForFunction(() => document.getElementById('st-message').classList.contains('error'), null, { timeout: 60_000 });
    const message = await page.locator('#st-message').innerText();
    assert(message.includes('too complex'), `the status says: ${message}`);
    return page;
  }],
];
