// Time to the first frame of each display mode under emulated bandwidths, for
// docs/BENCHMARKS.md ("Adaptive delivery"). For every example, bandwidth and mode: a fresh
// page with the mode chosen in the delivery menu (so the engine does not switch it) on a link
// throttled by CDP from the start (LATENCY_MS each way), timed by the page's own marks
// (web/js/frames.js): from the moment the mode takes the model to its first frame, and from
// the navigation. The client probe runs as on any visit and shares the link. The row without a
// throttle (loopback) is the anchor. `MBPS=0.5,1 node measure.mjs` measures some bandwidths
// only (`none` for the anchor).
//
//   WRMR_BIN=target/release/wrmr node web/tests/measure.mjs [EXAMPLE.hf ...]
//
// Prints one Markdown table row per example and bandwidth.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { freePort, startServer, launchBrowser, openPage } from './harness.mjs';

const BANDWIDTHS = (process.env.MBPS ?? 'none,0.5,1,2,4,8,14').split(',').map((b) => (b === 'none' ? null : Number(b)));
const LATENCY_MS = 40;
const MODES = ['server-images', 'server-mesh', 'client-mesh', 'client-raymarch'];
const EXAMPLES = process.argv.slice(2).length ? process.argv.slice(2) : ['infinity.hf', 'csg_colours.hf'];
const TIMEOUT_MS = 90_000;

async function firstFrame(browser, url, example, mode, mbps) {
  const network = mbps === null ? undefined : { mbps, latency: LATENCY_MS };
  let page;
  try {
    page = await openPage(browser, url, { hash: `#example=${example}`, mode, network, timeout: TIMEOUT_MS });
    await page.waitForFunction((m) => performance.getEntriesByName(`wrmr:ttff:${m}`).length > 0, mode, { timeout: TIMEOUT_MS, polling: 50 });
    return await page.evaluate((m) => ({
      fromMode: performance.getEntriesByName(`wrmr:ttff:${m}`)[0].duration,
      fromNavigation: performance.getEntriesByName(`wrmr:first-frame:${m}`)[0].startTime,
    }), mode);
  } catch {
    return null;
  } finally {
    await page?.context().close();
  }
}

const seconds = (ms) => (ms / 1000).toFixed(ms < 10_000 ? 2 : 1);

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-measure-'));
const server = await startServer({ port: await freePort(), data: work });
const browser = await launchBrowser();
try {
  console.log(`| example | Mbit/s | ${MODES.join(' | ')} |`);
  console.log(`|---|---:|${MODES.map(() => '---:').join('|')}|`);
  for (const example of EXAMPLES) {
    for (const mbps of BANDWIDTHS) {
      const cells = [];
      for (const mode of MODES) {
        const t = await firstFrame(browser, server.url, example, mode, mbps);
        cells.push(t ? `${seconds(t.fromMode)} (${seconds(t.fromNavigation)})` : `> ${TIMEOUT_MS / 1000}`);
      }
      console.log(`| ${example} | ${mbps ?? 'none'} | ${cells.join(' | ')} |`);
    }
  }
} finally {
  await browser.close();
  await server.stop();
  fs.rmSync(work, { recursive: true, force: true });
}
