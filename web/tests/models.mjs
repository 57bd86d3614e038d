// Models for the Node-side checks and benchmarks of the client: the bundled examples (or any
// .hf file) as the JavaScript modules `wrmr convert --to js` writes, with the `@param`
// defaults the client's sliders start at. WRMR_BIN names the wrmr binary (default
// target/release/wrmr). Needs no browser.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

export const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const wrmrBin = process.env.WRMR_BIN ?? path.join(repoRoot, 'target/release/wrmr');

/** Runs wrmr with `args` and returns its standard output. */
export const wrmr = (...args) => execFileSync(wrmrBin, args, { encoding: 'utf8', maxBuffer: 1 << 30 });

/** The example files, sorted, as paths. */
export const examples = () => fs.readdirSync(path.join(repoRoot, 'examples'))
  .filter((f) => f.endsWith('.hf')).sort().map((f) => path.join(repoRoot, 'examples', f));

/** The `@param` defaults of a source, as a[] (missing ones 0), as the client's sliders give them. */
export function paramDefaults(source) {
  const a = [];
  for (const [, index, value] of source.matchAll(/^--\s*@param\s+a\[(\d+)\]\s+\S+\s+\S+\s*=\s*(\S+)/gm)) a[index - 1] = Number(value);
  return Array.from(a, (v) => v ?? 0);
}

/** The model of `file` converted into folder `dir` and imported: { model, params }. */
export async function loadModel(file, dir) {
  const module = path.join(dir, `${path.basename(file, '.hf')}.mjs`);
  wrmr('convert', file, '--to', 'js', '-o', module);
  return { model: await import(pathToFileURL(module)), params: paramDefaults(fs.readFileSync(file, 'utf8')) };
}
