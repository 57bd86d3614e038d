// Browser tests of adaptive delivery on the main page: a browser without WebGL gets the
// server's pictures, live frames that follow an orbit drag and image slides that turn by
// arrow keys, drags and auto-rotation while fetching only the views near the one on show; a
// strong client on a throttled link ray-marches; a chosen mode stays whatever the link does,
// and Automatic takes over again at once with the mode for the slower link; and a link that
// slows mid-session switches the page's mode once its periodic probe has measured it.
import { launchBrowser, openPage, throttle, canvasPixels, centreCoverage, pixelDifference, assert } from './harness.mjs';

const SMALL = { width: 800, height: 520 };
/** The screen the engine sizes its estimates by; the adaptive session tests (adapt.test.mjs) decide on it too. */
const SCREEN = { width: 1024, height: 768 };

/** Two balls and a block, coloured apart, so that every side of it looks different. */
const LOPSIDED = `-- a lopsided test model: a ball, a smaller one along +x and a block along +y
lopsided(x[3], a[1], s[3])
{
  array c[3], d[3], v[3];
  c = [0, 0, 0];
  d = [6, 0, 0];
  v = [-2, 3, -2];
  s[1] = 0.9; s[2] = 0.3; s[3] = 0.2;
  if x[1] > 3.5 then
    s[1] = 0.2; s[3] = 0.9;
  endif;
  if x[2] > 3.5 then
    s[1] = 0.2; s[2] = 0.8;
  endif;
  lopsided = hfSphere(x, c, 4) | hfSphere(x, d, 2.5) | hfBlock(x, v, 4, 6, 4);
}
`;

/**
 * This machine's GPU is SwiftShader, which the engine rightly counts as weak, so the rows of
 * the decision table for strong clients are tested by presenting a strong desktop's hardware
 * in the profiles the page sends; the network figures stay the probe's own measurements.
 */
const STRONG = { renderer: 'ANGLE (NVIDIA, NVIDIA GeForce RTX 3060 Direct3D11)', gpu_frame_ms: 1, cores: 8, memory_gb: 8, js_score: 400 };

function presentHardware(hardware) {
  const send = WebSocket.prototype.send;
  WebSocket.prototype.send = function sendWithHardware(data) {
    const message = typeof data === 'string' && this.url.endsWith('/api/session') ? JSON.parse(data) : null;
    if (message?.type === 'profile') {
      window.sentProfile = { ...message.profile, ...hardware }; // what the engine decides from
      data = JSON.stringify({ ...message, profile: window.sentProfile });
    }
    return send.call(this, data);
  };
}

/** The server's picture on show, scaled to a 64x48 grid of RGBA bytes. */
function picturePixels(page) {
  return page.evaluate(() => {
    const grid = Object.assign(document.createElement('canvas'), { width: 64, height: 48 });
    const ctx = grid.getContext('2d');
    ctx.drawImage(document.getElementById('picture'), 0, 0, grid.width, grid.height);
    return Array.from(ctx.getImageData(0, 0, grid.width, grid.height).data);
  });
}

const pictures = (page) => page.evaluate(() => ({ ...document.getElementById('pictures').dataset }));

/** Waits until the pictures' data attributes pass `test`, read from the page every 100 ms. */
async function waitPictures(page, test, arg, timeout = 90_000) {
  // The test runs here, on the dataset read from the page: the page's CSP forbids compiling
  // a function from text inside it.
  const until = Date.now() + timeout;
  while (!test(await pictures(page), arg)) {
    if (Date.now() > until) {
      throw new Error(`the pictures did not pass ${test} with ${arg} in ${timeout / 1000} s: ${JSON.stringify(await pictures(page))}, ${await page.locator('#st-message').innerText()}`);
    }
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
}

/** Waits for the engine's decision to be `mode`, with the viewer in it, and returns the reason. */
async function waitMode(page, mode, timeout = 60_000) {
  try {
    await page.waitForFunction((m) => document.body.dataset.delivery === m && document.getElementById('display-modes').dataset.current === m, mode, { timeout, polling: 100 });
  } catch {
    const now = await page.evaluate(async () => `${(await import('/js/main.js')).modes.current.name}: ${document.getElementById('delivery-reason').textContent}`);
    throw new Error(`the mode did not become ${mode} in ${timeout / 1000} s; it is ${now}`);
  }
  return page.locator('#delivery-reason').innerText();
}

/** Measures the browser and its link `times` times, as the periodic probe would. */
async function measure(page, times) {
  for (let n = 0; n < times; n++) await page.evaluate(async () => (await import('/js/main.js')).delivery.measureNow());
}

const cameraOf = (page) => page.evaluate(async () => (await import('/js/main.js')).viewer.camera.position.toArray());

/**
 * The page with the mode left to the engine, once it has decided: on `hash`, with `hardware`
 * presented as the client's and the `network` throttled from the start.
 */
async function decidedPage(browser, url, { hash, hardware, network, deviceScaleFactor, clock }) {
  const page = await openPage(browser, url, {
    hash, viewport: SMALL, screen: SCREEN, deviceScaleFactor, mode: null, network, clock, ...(hardware && { init: presentHardware, initArg: hardware }),
  });
  await page.waitForFunction(() => document.body.dataset.compile === 'ok' && Number(document.body.dataset.decisions) > 0, null, { timeout: 90_000 });
  return page;
}

/** Saves `source` as a model and returns the link that opens it. */
async function saved(url, name, source) {
  const response = await fetch(`${url}/api/models`, { method: 'POST', body: JSON.stringify({ name, source }) });
  assert(response.ok, `saving ${name}: ${response.status}`);
  return `#model=${(await response.json()).id}`;
}

/** A model a strong client ray-marches on a slow link, its shader well ahead of meshing it. */
const RAY_MARCHED = '#example=csg_colours.hf';
/** A link as slow as a poor mobile one, in Mbit/s. */
const SLOW_MBPS = 0.06;
/** How often the page measures again (web/js/main.js; "every 30 s" in docs/API.md). */
const PROBE_PERIOD_MS = 30_000;

const viewOf = (page) => page.evaluate(async () => {
  const { viewer } = await import('/js/main.js');
  return { eye: viewer.camera.position.toArray(), target: viewer.controls.target.toArray() };
});

export const tests = [
  ['delivery: without WebGL the server\'s pictures follow the camera and the image slides turn', async ({ url }) => {
    const browser = await launchBrowser(['--disable-webgl']);
    try {
      // Pictures of a quarter of the viewer's size on each side: the tests' server is a debug build.
      const page = await decidedPage(browser, url, { hash: await saved(url, 'lopsided', LOPSIDED), deviceScaleFactor: 0.25 });
      const reason = await waitMode(page, 'server-images');
      assert(reason.includes('WebGL is not available, so the server sends pictures'), `reason: ${reason}`);
      await page.waitForFunction(() => document.body.dataset.busy === 'false' && document.getElementById('pictures').dataset.quality === 'full', null, { timeout: 90_000 });
      const before = await picturePixels(page);
      const { frames } = await pictures(page);

      // An orbit drag: drafts while it moves, then a full frame of the new view.
      const box = await page.locator('#viewer').boundingBox();
      const [cx, cy] = [box.x + box.width / 2, box.y + box.height / 2];
      await page.mouse.move(cx, cy);
      await page.mouse.down();
      await page.mouse.move(cx + 120, cy + 20, { steps: 6 });
      await page.mouse.up();
      await waitPictures(page, (d, n) => Number(d.frames) > n + 1 && d.quality === 'full' && Number(d.drafts) > 0, Number(frames));
      const turned = await picturePixels(page);
      assert(pixelDifference(before, turned) > 2, `the live view did not change: ${pixelDifference(before, turned).toFixed(2)}`);

      // The slides: one view at a time, turned by a key and by a drag, a few views fetched.
      await page.click('[data-images="slides"]');
      await page.locator('#slides-grid').selectOption('22x22');
      await waitPictures(page, (d) => d.grid === '22x22' && !!d.slide);
      const first = await pictures(page);
      const slide = await picturePixels(page);
      await page.locator('#pictures').focus();
      await page.keyboard.press('ArrowLeft');
      await waitPictures(page, (d, s) => d.slide && d.slide !== s, first.slide);
      const next = await pictures(page);
      const [i0, j0] = first.slide.split(',').map(Number);
      const [i1, j1] = next.slide.split(',').map(Number);
      assert(i1 === (i0 + 1) % 22 && j1 === j0, `ArrowLeft went from ${first.slide} to ${next.slide}`);
      const keyed = await picturePixels(page);
      assert(pixelDifference(slide, keyed) > 1, `the next slide looks the same: ${pixelDifference(slide, keyed).toFixed(2)}`);
      // The camera follows the slide, so a 3-D mode would show the same view.
      const eye = await cameraOf(page);
      const azimuth = (Math.atan2(eye[1], eye[0]) * 180) / Math.PI;
      assert(Math.abs((((azimuth - (360 * i1) / 22) % 360) + 540) % 360 - 180) < 0.01, `the camera looks from ${azimuth.toFixed(1)}°, the slide from ${(360 * i1) / 22}°`);

      await page.mouse.move(cx, cy);
      await page.mouse.down();
      await page.mouse.move(cx - 200, cy, { steps: 8 });
      await page.mouse.up();
      await waitPictures(page, (d, s) => d.slide !== s, next.slide);
      const dragged = (await pictures(page)).slide.split(',').map(Number);
      assert(dragged[0] !== i1 && dragged[1] === j1, `a sideways drag went from ${next.slide} to ${dragged}`);

      // Auto-rotation turns it on its own; the buffer holds a few views, not the matrix.
      await page.locator('#slides-speed').fill('90');
      const spinning = (await pictures(page)).slide;
      await waitPictures(page, (d, s) => d.slide !== s, spinning, 30_000);
      await page.locator('#slides-speed').fill('0');
      const fetched = Number((await pictures(page)).fetched);
      assert(fetched > 5 && fetched < 80, `${fetched} of the 484 slides were fetched`);
      return page;
    } finally {
      await browser.close();
    }
  }],

  ['delivery: a strong client on a throttled link ray-marches', async ({ browser, url }) => {
    const page = await decidedPage(browser, url, { hash: RAY_MARCHED, hardware: STRONG, network: { mbps: 2, latency: 300 } });
    const reason = await waitMode(page, 'client-raymarch');
    assert(reason.includes('ray-marches') && /\d Mbit\/s/.test(reason), `reason: ${reason}`);
    await page.waitForFunction(() => Number(document.getElementById('viewer').dataset.frames) > 0, null, { timeout: 60_000 });
    const marks = await page.evaluate(() => performance.getEntriesByName('wrmr:ttff:client-raymarch').length);
    assert(marks === 1, `${marks} first-frame measures of client-raymarch`);
    return page;
  }],

  ['delivery: a chosen mode stays on a throttled link, and Automatic takes over at once', async ({ browser, url }) => {
    const page = await decidedPage(browser, url, { hash: RAY_MARCHED, hardware: STRONG });
    await page.locator('#delivery-menu').selectOption('server-mesh');
    await waitMode(page, 'server-mesh');
    await page.waitForFunction(() => document.getElementById('delivery-reason').dataset.state === 'pinned', null, { timeout: 30_000 });
    const chosen = await page.locator('#delivery-reason').innerText();
    assert(chosen.includes('You chose server-mesh'), `reason: ${chosen}`);
    const decisions = await page.evaluate(() => Number(document.body.dataset.decisions));
    await throttle(page, 0.5, 300);
    await measure(page, 3);
    await page.waitForFunction((n) => Number(document.body.dataset.decisions) >= n + 3, decisions, { timeout: 30_000 });
    assert((await page.evaluate(async () => (await import('/js/main.js')).modes.current.name)) === 'server-mesh', 'the pinned mode was left');
    assert((await page.evaluate(() => localStorage.getItem('wrmr.override'))) === 'server-mesh', 'the choice is not kept');

    await page.locator('#delivery-menu').selectOption('');
    await waitMode(page, 'client-raymarch', 30_000);
    assert((await page.evaluate(() => localStorage.getItem('wrmr.override'))) === null, 'Automatic kept the old choice');
    return page;
  }],

  ['delivery: a link that slows mid-session switches the page at its periodic probes, keeping the camera', async ({ browser, url }) => {
    // A strong client on a fast link (20 Mbit/s: fast, yet the server's 1.3 MB mesh would
    // take longer) ray-marches this example; on a link as slow as a poor mobile one its shader
    // (13 kB) takes so much longer to arrive than its JavaScript module (4 kB) that meshing in
    // the browser shows the model first.
    const page = await decidedPage(browser, url, { hash: RAY_MARCHED, hardware: STRONG, clock: true, network: { mbps: 20, latency: 0 } });
    await waitMode(page, 'client-raymarch');
    await page.waitForFunction(() => Number(document.getElementById('viewer').dataset.frames) > 0, null, { timeout: 60_000 });
    const view = await page.evaluate(async () => {
      const { camera, controls } = (await import('/js/main.js')).viewer;
      camera.position.set(-31, -22, 28);
      controls.update();
      return { eye: camera.position.toArray(), target: controls.target.toArray() };
    });
    const decided = await page.evaluate(() => Number(document.body.dataset.decisions));
    const meshes = await page.evaluate(() => Number(document.getElementById('st-mesh').dataset.count ?? 0));

    // The link slows; only the page's own periodic probe measures it, and the engine takes
    // three profiles in a row to leave the mode it is in.
    await throttle(page, SLOW_MBPS, 40);
    for (let n = 1; n <= 3; n++) {
      await page.clock.fastForward(PROBE_PERIOD_MS);
      await page.waitForFunction((d) => Number(document.body.dataset.decisions) >= d, decided + n, { timeout: 60_000, polling: 100 });
    }
    const reason = await waitMode(page, 'client-mesh', 30_000);

    // The mode is the one the engine picks for the profile the page sent last.
    const profile = await page.evaluate(() => window.sentProfile);
    assert(profile.bandwidth_mbps < SLOW_MBPS * 1.3, `the probe measured ${profile.bandwidth_mbps} Mbit/s under a ${SLOW_MBPS} Mbit/s throttle`);
    const examples = (await (await fetch(`${url}/api/examples`)).json()).examples;
    const source = examples.find((e) => `#example=${e.file}` === RAY_MARCHED).source;
    const engine = await (await fetch(`${url}/api/adapt`, { method: 'POST', body: JSON.stringify({ profile, source }) })).json();
    assert(engine.mode === 'client-mesh', `the engine picks ${engine.mode} for the last profile: ${engine.reason}`);
    // The page says so: the mode control, and the reason in the server's words.
    assert((await page.locator('#display-modes').getAttribute('data-current')) === 'client-mesh', 'the mode control shows another mode');
    assert(reason.startsWith('Client mesh: ') && /browser meshes the model itself\b.* its \d+ kB module crosses the 0\.\d+ Mbit\/s link/.test(reason), `reason: ${reason}`);

    // The camera stayed where it was turned to, and the browser's own mesh (counted by the
    // status line) is drawn from there.
    await page.waitForFunction((n) => Number(document.getElementById('st-mesh').dataset.count ?? 0) > n && document.body.dataset.busy === 'false', meshes, { timeout: 120_000, polling: 100 });
    const after = await viewOf(page);
    const moved = Math.max(...after.eye.map((v, i) => Math.abs(v - view.eye[i])), ...after.target.map((v, i) => Math.abs(v - view.target[i])));
    assert(moved < 1e-6, `the camera moved by ${moved} across the switch: ${JSON.stringify(view)} -> ${JSON.stringify(after)}`);
    await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
    const drawn = centreCoverage(await canvasPixels(page));
    assert(drawn > 0.2, `the client mesh covers ${drawn} of the centre`);
    return page;
  }],
];
