// Browser tests of the client probe (web/js/probe.js) and the adaptive session
// (web/js/adaptive.js) against the real server: what this headless Chromium reports about
// itself with and without WebGL, the bandwidth it measures under a CDP-throttled network,
// and a session whose mode changes when the network does.
import { launchBrowser, throttle, assert } from './harness.mjs';
import { ball } from './client.test.mjs';

/**
 * A page of the server's origin with the two modules loaded and the session's decisions
 * collected. The page is the server's own /api/health: Chromium lets only a page served from
 * the loopback address open a WebSocket to it (local network access checks).
 */
async function openProbePage(browser, url) {
  const context = await browser.newContext({ viewport: { width: 1024, height: 768 } });
  const page = await context.newPage();
  page.errors = [];
  page.on('pageerror', (error) => page.errors.push(error.message));
  await page.goto(`${url}/api/health`);
  await page.evaluate(async () => {
    window.probe = await import('/js/probe.js');
    const { connectAdaptive } = await import('/js/adaptive.js');
    window.decisions = [];
    window.failures = [];
    window.startSession = (model) => {
      window.session = connectAdaptive({
        interval: 3600000,
        onDecision: (d) => window.decisions.push(d),
        onError: (e) => window.failures.push(e),
      });
      window.session.setModel(model);
    };
  });
  return page;
}

/** Waits for the session's `count`-th decision and returns it. */
async function decision(page, count, timeout = 120_000) {
  await page.waitForFunction((n) => window.decisions.length >= n || window.failures.length, count, { timeout, polling: 100 });
  const failures = await page.evaluate(() => window.failures);
  assert(!failures.length, `the session failed: ${JSON.stringify(failures)}`);
  return page.evaluate((n) => window.decisions[n - 1], count);
}

/**
 * A model with a big mesh (a gyroid lattice filling the box) that is costly to evaluate (tiny
 * terms added in a loop): over a fast link the server's mesh comes first, over a slow one
 * its megabytes take far longer than pictures.
 */
const LATTICE = `-- a gyroid lattice filling the box, costly to evaluate
lattice(x[3], a[1])
{
  g = sin(x[1])*cos(x[2]) + sin(x[2])*cos(x[3]) + sin(x[3])*cos(x[1]);
  r = 0;
  i = 0;
  while i < 20 loop
    r = r + sin(x[1] * i + x[2]) * 0.000001;
    i = i + 1;
  endloop;
  lattice = g + r;
}
`;

export const tests = [
  ['probe: Chromium reports WebGL 2 and a SwiftShader GPU, and the server does the work', async ({ browser, url }) => {
    const page = await openProbePage(browser, url);
    const profile = await page.evaluate(() => window.probe.measure());
    assert(profile.webgl === 2, `webgl ${profile.webgl}`);
    assert(/SwiftShader/.test(profile.renderer), `renderer ${profile.renderer}`);
    assert(profile.gpu_limits.max_texture_size >= 2048, `limits ${JSON.stringify(profile.gpu_limits)}`);
    assert(profile.gpu_frame_ms > 0 && profile.js_score > 0, `benchmarks ${profile.gpu_frame_ms} ms, ${profile.js_score} Mop/s`);
    assert(profile.cores >= 1 && profile.device === 'desktop', `cores ${profile.cores}, device ${profile.device}`);
    assert(profile.screen_width > 0 && profile.pixel_ratio === 1, `screen ${profile.screen_width}, ratio ${profile.pixel_ratio}`);
    assert(profile.os === 'Linux' && /\d/.test(profile.browser), `os ${profile.os}, browser ${profile.browser}`);
    assert(profile.bandwidth_mbps > 20 && profile.latency_ms < 200, `${profile.bandwidth_mbps} Mbit/s, ${profile.latency_ms} ms`);

    await page.evaluate((source) => window.startSession({ source }), ball(3));
    const first = await decision(page, 1);
    // Weak hardware: the server does the work, a mesh or (on this fast loopback link, for
    // so small a model) pictures.
    assert(['server-mesh', 'server-images'].includes(first.mode), `mode ${first.mode}: ${first.reason}`);
    assert(first.reason.startsWith('The GPU is a software renderer (swiftshader)'), first.reason);
    assert(first.switched === true && Object.keys(first.estimates).length === 4, JSON.stringify(first));
    // The user's choice wins, and says so.
    await page.evaluate(() => window.session.override('client-raymarch'));
    const pinned = await decision(page, 2);
    assert(pinned.mode === 'client-raymarch' && pinned.reason.startsWith('You chose client-raymarch'), JSON.stringify(pinned));
    await page.evaluate(() => window.session.close());
    return page;
  }],

  ['probe: Chromium without WebGL reports webgl 0 and gets pictures', async ({ url }) => {
    const browser = await launchBrowser(['--disable-webgl']);
    try {
      const page = await openProbePage(browser, url);
      const profile = await page.evaluate(() => window.probe.measure());
      assert(profile.webgl === 0 && profile.renderer === '', `webgl ${profile.webgl}, renderer ${profile.renderer}`);
      assert(profile.gpu_frame_ms === undefined, `a GPU benchmark without WebGL: ${profile.gpu_frame_ms}`);
      await page.evaluate((source) => window.startSession({ source }), ball(3));
      const first = await decision(page, 1);
      assert(first.mode === 'server-images', `mode ${first.mode}`);
      assert(first.reason.startsWith('WebGL is not available, so the server sends pictures'), first.reason);
      assert(first.estimates['client-raymarch'] === null && first.estimates['server-images'] > 0, JSON.stringify(first.estimates));
      return page;
    } finally {
      await browser.close();
    }
  }],

  ['probe: a throttled network measures the throttle\'s bandwidth and latency', async ({ browser, url }) => {
    const page = await openProbePage(browser, url);
    await throttle(page, 2, 60);
    const { latency, mbps } = await page.evaluate(async () => {
      const latency = await window.probe.measureLatency();
      return { latency, mbps: await window.probe.measureBandwidth({ latencyMs: latency }) };
    });
    assert(latency >= 55 && latency < 400, `latency ${latency} ms under a 60 ms throttle`);
    assert(mbps > 2 * 0.7 && mbps < 2 * 1.3, `${mbps.toFixed(2)} Mbit/s measured under a 2 Mbit/s throttle`);
    return page;
  }],

  ['adaptive: a slower network mid-session switches the mode after it lasts', async ({ browser, url }) => {
    const page = await openProbePage(browser, url);
    await page.evaluate((source) => window.startSession({ source }), LATTICE);
    const first = await decision(page, 1);
    assert(first.mode === 'server-mesh', `unthrottled: ${first.mode}: ${first.reason}`);
    // Slow enough that the mesh's megabytes lose by far: the server's cost of a picture is
    // its own timing, which a loaded machine inflates several times.
    await throttle(page, 0.2, 40);
    const later = [];
    for (let n = 2; n <= 4; n++) {
      await page.evaluate(() => window.session.measureNow());
      later.push(await decision(page, n));
    }
    const modes = later.map((d) => `${d.mode}${d.switched ? ' (switched)' : ''}`);
    assert(later[0].mode === 'server-mesh' && !later[0].switched, `held at first: ${modes}: ${later[0].reason}`);
    assert(later[2].mode === 'server-images' && later[2].switched, `then switched: ${modes}: ${later[2].reason}`);
    await page.evaluate(() => window.session.close());
    return page;
  }],
];
