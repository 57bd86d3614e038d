// Makes docs/screenshot.png, the picture in the README: the page at 1280x800 with an example
// at its finest live resolution, against a real server as the tests start it. Quantised with
// pngquant when that is installed, to keep the file small.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { freePort, startServer, launchBrowser, openPage, waitForMesh, repoRoot } from './harness.mjs';

const example = process.argv[2] ?? 'hemisphere_lattice.hf';
const out = path.join(repoRoot, 'docs/screenshot.png');
const data = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-shot-'));
const server = await startServer({ port: await freePort(), data });
const browser = await launchBrowser();
try {
  const page = await openPage(browser, server.url, { hash: `#example=${example}`, viewport: { width: 1280, height: 800 } });
  await waitForMesh(page, 160);
  await page.screenshot({ path: out });
} finally {
  await browser.close();
  await server.stop();
  fs.rmSync(data, { recursive: true, force: true });
}
const quantised = spawnSync('pngquant', ['--force', '--skip-if-larger', '--quality=70-95', '--output', out, out]);
console.log(`${out}: ${fs.statSync(out).size} bytes${quantised.error ? ' (pngquant not installed)' : ''}`);
