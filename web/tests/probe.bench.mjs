// Benchmark of the adaptive engine's inputs (docs/BENCHMARKS.md, "Adaptive delivery"):
// 1. the client probe's GPU and JavaScript benchmarks in this Chromium (SwiftShader);
// 2. the client probe's bandwidth and latency under CDP-emulated networks, against the
//    throttle (the anchor), and how long one probe takes;
// 3. the server's model costs (POST /api/adapt) against what they estimate, measured in the
//    same run: the triangles and time of the real /api/mesh at the resolution shown.
// `WRMR_BIN=target/release/wrmr node web/tests/probe.bench.mjs [ROUNDS]` prints Markdown tables.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { freePort, startServer, launchBrowser, repoRoot } from './harness.mjs';

const ROUNDS = Number(process.argv[2] ?? 3);
const BANDWIDTHS = [0.5, 1, 2, 4, 8, 14];
const LATENCY_MS = 40;
const median = (values) => [...values].sort((a, b) => a - b)[Math.floor(values.length / 2)];

async function probeTable(browser, url) {
  console.log(`| throttle Mbit/s | measured Mbit/s (median of ${ROUNDS}) | error | latency ms (throttle ${LATENCY_MS}) | probe s |`);
  console.log('|---|---|---|---|---|');
  for (const mbps of BANDWIDTHS) {
    const context = await browser.newContext();
    const page = await context.newPage();
    await page.goto(`${url}/api/health`);
    const cdp = await context.newCDPSession(page);
    await cdp.send('Network.enable');
    await cdp.send('Network.emulateNetworkConditions', {
      offline: false, latency: LATENCY_MS, downloadThroughput: (mbps * 1e6) / 8, uploadThroughput: (mbps * 1e6) / 8,
    });
    const runs = [];
    for (let i = 0; i < ROUNDS; i++) {
      runs.push(await page.evaluate(async () => {
        const probe = await import('/js/probe.js');
        const started = performance.now();
        const latency = await probe.measureLatency();
        const bandwidth = await probe.measureBandwidth({ latencyMs: latency });
        return { latency, bandwidth, seconds: (performance.now() - started) / 1000 };
      }));
    }
    const measured = median(runs.map((r) => r.bandwidth));
    console.log(`| ${mbps} | ${measured.toFixed(2)} | ${(((measured - mbps) / mbps) * 100).toFixed(1)} % | ${median(runs.map((r) => r.latency)).toFixed(0)} | ${median(runs.map((r) => r.seconds)).toFixed(1)} |`);
    await context.close();
  }
}

/** The probe's hardware benchmarks, each in a fresh page (they run once per page). */
async function hardwareTable(browser, url) {
  console.log(`| round | gpu_frame_ms | js_score Mop/s | whole probe s |`);
  console.log('|---|---|---|---|');
  for (let i = 1; i <= ROUNDS; i++) {
    const context = await browser.newContext();
    const page = await context.newPage();
    await page.goto(`${url}/api/health`);
    const r = await page.evaluate(async () => {
      const probe = await import('/js/probe.js');
      const started = performance.now();
      const profile = await probe.measure();
      return { ...profile, seconds: (performance.now() - started) / 1000 };
    });
    console.log(`| ${i} | ${r.gpu_frame_ms.toFixed(1)} | ${r.js_score.toFixed(0)} | ${r.seconds.toFixed(2)} |`);
    await context.close();
  }
}

async function post(url, route, body) {
  const started = performance.now();
  const response = await fetch(`${url}${route}`, { method: 'POST', body: JSON.stringify(body) });
  const bytes = await response.arrayBuffer();
  if (!response.ok) throw new Error(`${route}: ${response.status} ${Buffer.from(bytes).toString()}`);
  return { ms: performance.now() - started, bytes };
}

async function costTable(url) {
  const { examples } = await (await fetch(`${url}/api/examples`)).json();
  console.log(`| example | tape ops | /api/adapt ms | triangles at 96: estimated / made | mesh ms at 96: estimated / made | JS kB | shader kB |`);
  console.log('|---|---|---|---|---|---|---|');
  for (const example of examples) {
    const adapts = [];
    const meshes = [];
    let cost = null;
    let triangles = 0;
    for (let i = 0; i < ROUNDS; i++) {
      const adapt = await post(url, '/api/adapt', { profile: {}, source: example.source });
      cost = JSON.parse(Buffer.from(adapt.bytes).toString()).cost;
      adapts.push({ ms: adapt.ms, mesh: cost.server_mesh_ms });
      const mesh = await post(url, '/api/mesh', { source: example.source, resolution: cost.mesh_resolution });
      meshes.push(mesh.ms);
      triangles = new DataView(mesh.bytes).getUint32(12, true);
    }
    const kb = (b) => (b === null ? 'none' : (b / 1000).toFixed(1));
    console.log(`| ${example.name} | ${cost.tape_ops} | ${median(adapts.map((a) => a.ms)).toFixed(0)} | ${cost.mesh_triangles} / ${triangles} | ${median(adapts.map((a) => a.mesh)).toFixed(0)} / ${median(meshes).toFixed(0)} | ${kb(cost.js_bytes)} | ${kb(cost.shader_bytes)} |`);
  }
}

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-probe-bench-'));
const server = await startServer({ port: await freePort(), data: work });
const browser = await launchBrowser();
try {
  console.log(`wrmr probe benchmark: ${os.cpus().length} cores, ${process.env.WRMR_BIN ?? 'cargo run'}, repo ${repoRoot}\n`);
  await hardwareTable(browser, server.url);
  console.log('');
  await probeTable(browser, server.url);
  console.log('');
  await costTable(server.url);
} finally {
  await browser.close();
  await server.stop();
  fs.rmSync(work, { recursive: true, force: true });
}
