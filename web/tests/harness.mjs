// What the browser tests share: the real wrmr server (the binary WRMR_BIN, else `cargo run -p
// wrmr --`) on a free port with a data folder, headless Chromium launched as
// ../shared/BROWSER.md says, and helpers that act on the page as a user does and read back
// what it shows (canvas pixels, the status line, the editor's markers).
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

export const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const CHROMIUM = '/usr/bin/chromium';

export function freePort() {
  return new Promise((resolve, reject) => {
    const server = net.createServer();
    server.on('error', reject);
    server.listen(0, '127.0.0.1', () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/** A running `wrmr serve`; `stop()` ends it and waits for it to exit. */
export async function startServer({ port, data }) {
  const args = ['serve', '--addr', `127.0.0.1:${port}`, '--data', data];
  const [command, commandArgs] = process.env.WRMR_BIN
    ? [process.env.WRMR_BIN, args]
    : ['cargo', ['run', '--quiet', '-p', 'wrmr', '--', ...args]];
  const child = spawn(command, commandArgs, { cwd: repoRoot, stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  child.stdout.on('data', (d) => { log += d; });
  child.stderr.on('data', (d) => { log += d; });
  const exited = new Promise((resolve) => child.on('exit', resolve));
  const url = `http://127.0.0.1:${port}`;
  // `cargo run` may have to build first, so allow it time; the binary starts at once.
  const deadline = Date.now() + (process.env.WRMR_BIN ? 30_000 : 900_000);
  for (;;) {
    if (child.exitCode !== null) throw new Error(`the server exited (${child.exitCode}):\n${log}`);
    try {
      const health = await fetch(`${url}/api/health`);
      if (health.ok) break;
    } catch { /* not listening yet */ }
    if (Date.now() > deadline) {
      child.kill('SIGKILL');
      throw new Error(`the server did not answer /api/health in time:\n${log}`);
    }
    await sleep(150);
  }
  return {
    url,
    log: () => log,
    async stop() {
      if (child.exitCode === null) {
        child.kill('SIGTERM');
        const timer = setTimeout(() => child.kill('SIGKILL'), 10_000);
        await exited;
        clearTimeout(timer);
      }
    },
  };
}

export function browserAvailable() {
  return fs.existsSync(CHROMIUM);
}

/** Headless Chromium as BROWSER.md launches it, with `extraArgs` (e.g. to take WebGL away). */
export function launchBrowser(extraArgs = []) {
  const userData = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-chromium-'));
  return chromium.launch({
    executablePath: CHROMIUM,
    ignoreDefaultArgs: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader', `--user-data-dir=${userData}`,
      '--remote-debugging-pipe', ...extraArgs],
  });
}

/**
 * A fresh page (its own storage) with the client open at `hash`; errors thrown in the page
 * are collected in `page.errors`, and the test fails on them. The display mode is pinned to
 * `mode` (as the delivery menu would), so tests of one pipeline do not see the adaptive engine
 * switch it; `mode: null` leaves the choice to the engine. `init` runs in the page before its
 * scripts, with `initArg`; `network: { mbps, latency }` throttles the page from the start;
 * `timeout` bounds the page's load (90 s by default: the test server is a debug build and
 * the machine may be busy). `clock: true` installs Playwright's clock (time runs as ever
 * until the test moves it on with `page.clock.fastForward`, which fires the page's timers
 * that fall due, its periodic probe). `beforeGoto(context, page)` runs just before the page
 * loads (to route requests or listen to the network from the first byte).
 */
export async function openPage(browser, url, { hash = '', viewport = { width: 1024, height: 768 }, mode = 'server-mesh', init, initArg, network, timeout = 90_000, clock, beforeGoto, ...options } = {}) {
  const context = await browser.newContext({ viewport, acceptDownloads: true, ...options });
  if (clock) await context.clock.install();
  await context.addInitScript((pinned) => {
    localStorage.setItem('wrmr.theme', 'dark');
    if (pinned && !localStorage.getItem('wrmr.override')) localStorage.setItem('wrmr.override', pinned);
  }, mode);
  if (init) await context.addInitScript(init, initArg);
  const page = await context.newPage();
  page.errors = [];
  page.on('pageerror', (error) => page.errors.push(error.message));
  if (network) await throttle(page, network.mbps, network.latency);
  if (beforeGoto) await beforeGoto(context, page);
  await page.goto(`${url}/${hash}`, { timeout });
  return page;
}

/** Waits until the pipeline rests with a mesh of at least `resolution` on screen. */
export async function waitForMesh(page, resolution, timeout = 120_000) {
  await page.waitForFunction((r) => {
    const mesh = document.getElementById('st-mesh');
    return document.body.dataset.busy === 'false' && Number(mesh.dataset.resolution) >= r;
  }, resolution, { timeout, polling: 100 });
  await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
}

/** Waits until a compile has answered and nothing is in flight. */
export async function waitForCompile(page, state, timeout = 60_000) {
  await page.waitForFunction((s) => document.body.dataset.compile === s && document.body.dataset.busy === 'false', state, { timeout, polling: 100 });
}

export async function triangles(page) {
  return Number(await page.locator('#st-mesh').getAttribute('data-triangles'));
}

/** Replaces the editor's text the way a user would: select all, then type (paste) the new text. */
export async function setSource(page, text) {
  await page.locator('.cm-content').click();
  await page.keyboard.press('ControlOrMeta+a');
  await page.keyboard.insertText(text);
}

/** The viewer's canvas scaled to a 64x48 grid of RGBA bytes (drawn with preserveDrawingBuffer). */
export function canvasPixels(page) {
  return page.evaluate(() => {
    const source = document.querySelector('#viewer canvas');
    const grid = Object.assign(document.createElement('canvas'), { width: 64, height: 48 });
    const ctx = grid.getContext('2d');
    ctx.drawImage(source, 0, 0, grid.width, grid.height);
    return Array.from(ctx.getImageData(0, 0, grid.width, grid.height).data);
  });
}

/** The share of the central half of the picture where something (not background) was drawn. */
export function centreCoverage(pixels) {
  let drawn = 0;
  let total = 0;
  for (let y = 12; y < 36; y++) {
    for (let x = 16; x < 48; x++) {
      total += 1;
      if (pixels[4 * (y * 64 + x) + 3] > 200) drawn += 1;
    }
  }
  return drawn / total;
}

/** The mean absolute difference of two pixel grids, per channel, 0..255. */
export function pixelDifference(a, b) {
  let sum = 0;
  for (let i = 0; i < a.length; i++) sum += Math.abs(a[i] - b[i]);
  return sum / a.length;
}

/** Emulates a network of `mbps` Mbit/s each way and `latency` ms (CDP); `null` lifts it. */
export async function throttle(page, mbps, latency = 0) {
  page.cdp ??= await page.context().newCDPSession(page);
  await page.cdp.send('Network.enable');
  const rate = mbps === null ? -1 : (mbps * 1e6) / 8;
  await page.cdp.send('Network.emulateNetworkConditions', {
    offline: false, latency: mbps === null ? 0 : latency, downloadThroughput: rate, uploadThroughput: rate,
  });
}

export function assert(condition, message) {
  if (!condition) throw new Error(message);
}
