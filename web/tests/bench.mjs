// Benchmarks of the browser back ends (docs/BENCHMARKS.md, "Browser back ends"):
//
//   node web/tests/bench.mjs mesh [FILE...]    client meshing in Node (web/js/mesher.js on the
//                                              modules `wrmr convert --to js` writes) at 32, 64
//                                              and 128 cells, beside `wrmr bench mesh --threads 1
//                                              --methods mc` at the same sizes, in the same run
//   node web/tests/bench.mjs shader [FILE...]  GLSL compile and link, first frame and later frames
//                                              of 256 x 256 in headless Chromium (SwiftShader)
//
// WRMR_BIN names the wrmr binary (build it with `cargo build --release -p wrmr`); the default
// files are every example. Prints a Markdown table; RUNS (default 3) timed runs per figure, the
// median reported; SIZES (default 32,64,128) the resolutions.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { polygonise } from '../js/mesher.js';
import { repoRoot, freePort, startServer, launchBrowser } from './harness.mjs';
import { paramDefaults as defaults, wrmr, wrmrBin as BIN } from './models.mjs';

const RUNS = Number(process.env.RUNS ?? 3);
const SIZES = (process.env.SIZES ?? '32,64,128').split(',').map(Number);
const [what, ...given] = process.argv.slice(2);
const files = given.length ? given : fs.readdirSync(path.join(repoRoot, 'examples'))
  .filter((f) => f.endsWith('.hf')).sort().map((f) => path.join(repoRoot, 'examples', f));
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-bench-'));
const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

async function mesh() {
  console.log('| model | cells | client (Node) ms | triangles | native 1 thread ms | triangles | client / native |');
  console.log('|---|---|---|---|---|---|---|');
  for (const file of files) {
    const module = path.join(work, `${path.basename(file, '.hf')}.mjs`);
    wrmr('convert', file, '--to', 'js', '-o', module);
    const model = await import(pathToFileURL(module));
    const params = defaults(fs.readFileSync(file, 'utf8'));
    const native = new Map(wrmr('bench', 'mesh', file, '--sizes', SIZES.join(','), '--threads', '1', '--methods', 'mc', '--runs', String(RUNS), '--json')
      .trim().split('\n').map((line) => JSON.parse(line)).map((m) => [m.size, m]));
    for (const resolution of SIZES) {
      const times = [];
      let triangles = 0;
      for (let run = 0; run < RUNS; run++) {
        const started = performance.now();
        triangles = polygonise(model, { params, resolution }).triangleCount;
        times.push(performance.now() - started);
      }
      const client = median(times);
      const n = native.get(resolution);
      console.log(`| ${path.basename(file)} | ${resolution} | ${client.toFixed(0)} | ${triangles} | ${n.ms.toFixed(1)} | ${n.triangles} | ${(client / n.ms).toFixed(1)} |`);
    }
  }
}

/** In the page: compiles `fragment`, then draws `frames` 256 x 256 frames of it, timing each. */
async function timeShader(page, fragment, frames) {
  return page.evaluate(async ([text, count]) => {
    const THREE = await import('/vendor/three.module.js');
    const canvas = Object.assign(document.createElement('canvas'), { width: 256, height: 256 });
    const gl = canvas.getContext('webgl2');
    const compile = (type, source) => {
      const shader = gl.createShader(type);
      gl.shaderSource(shader, source);
      gl.compileShader(shader);
      return shader;
    };
    const started = performance.now();
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl.VERTEX_SHADER, '#version 300 es\nin vec2 p;\nvoid main() { gl_Position = vec4(p, 0.0, 1.0); }\n'));
    gl.attachShader(program, compile(gl.FRAGMENT_SHADER, text));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) return { error: gl.getProgramInfoLog(program) };
    const compileMs = performance.now() - started;
    gl.useProgram(program);
    gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
    // The viewer's starting camera.
    const camera = new THREE.PerspectiveCamera(35, 1, 0.05, 500);
    camera.up.set(0, 0, 1);
    camera.position.set(26, -34, 20);
    camera.lookAt(0, 0, 0);
    camera.updateMatrixWorld();
    const inverse = new THREE.Matrix4().multiplyMatrices(camera.matrixWorld, camera.projectionMatrixInverse);
    const at = (name) => gl.getUniformLocation(program, name);
    gl.uniformMatrix4fv(at('u_inverseViewProjection'), false, inverse.elements);
    gl.uniform2f(at('u_resolution'), 256, 256);
    gl.uniform3f(at('u_light'), 0.3, -0.5, 0.8);
    gl.uniform3f(at('u_rimLight'), -0.6, 0.6, 0.3);
    gl.uniform3f(at('u_planeNormal'), 0, 0, 1);
    const pixel = new Uint8Array(4);
    const times = [];
    let drawn = 0;
    for (let i = 0; i < count; i++) {
      const t = performance.now();
      gl.drawArrays(gl.TRIANGLES, 0, 3);
      gl.readPixels(128, 128, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel); // waits for the frame
      times.push(performance.now() - t);
      drawn = pixel[3];
    }
    return { compileMs, times, centre: drawn };
  }, [fragment, frames]);
}

async function shader() {
  const port = await freePort();
  const data = path.join(work, 'data');
  fs.mkdirSync(data);
  process.env.WRMR_BIN = BIN;
  const server = await startServer({ port, data });
  const browser = await launchBrowser();
  try {
    const page = await (await browser.newContext()).newPage();
    await page.goto(`${server.url}/convert.html`);
    console.log('| model | shader KB | compile + link ms | first frame ms | later frames ms (median) |');
    console.log('|---|---|---|---|---|');
    for (const file of files) {
      const text = wrmr('convert', file, '--to', 'glsl');
      const result = await timeShader(page, text, RUNS + 1);
      if (result.error) {
        console.log(`| ${path.basename(file)} | ${(text.length / 1024).toFixed(0)} | did not link: ${result.error.split('\n')[0]} | | |`);
        continue;
      }
      const [first, ...later] = result.times;
      console.log(`| ${path.basename(file)} | ${(text.length / 1024).toFixed(0)} | ${result.compileMs.toFixed(0)} | ${first.toFixed(0)} | ${median(later).toFixed(0)} |`);
    }
  } finally {
    await browser.close();
    await server.stop();
  }
}

if (what === 'mesh') await mesh();
else if (what === 'shader') await shader();
else console.log('usage: node web/tests/bench.mjs mesh|shader [FILE...]');
fs.rmSync(work, { recursive: true, force: true });
