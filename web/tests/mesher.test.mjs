// Tests of the client's marching cubes (web/js/mesher.js, web/js/mc-tables.js) in Node, no
// browser: `node --test web/tests/mesher.test.mjs`, with WRMR_BIN naming the wrmr binary for
// the examples' modules and the server's meshes (crates/cli/tests/mesher.rs runs it so).
// - the tables, from the cube's geometry: faces wind outward, loops cover each crossing edge
//   once, and exactly the 12 nine-sided loop variants cannot be triangulated;
// - closed, oriented manifolds on every example at 32 cells, with the server's triangle count
//   (`wrmr mesh --json`) within 10%, and colours where the model has attributes;
// - adversarial fields: random lattice samples with zeros, NaN and infinities, saddles
//   everywhere, the loops that need a centre vertex, NaN, an all-inside box;
// - accuracy against analytic values: a sphere's volume within 1% at 64 cells, vertices on it
//   and radial normals; a ball's colours by hand; bad options and stopping.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, test } from 'node:test';
import { polygonise, grid, Stopped } from '../js/mesher.js';
import { AMBIGUOUS, EDGE_CORNERS, EDGE_FACES, FACE_CORNERS, LOOPS, edgeOf, triangulate } from '../js/mc-tables.js';
import { examples, loadModel, wrmr } from './models.mjs';

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-mesher-'));
after(() => fs.rmSync(work, { recursive: true, force: true }));

/** A module like the generated ones from a point function f(x, y, z) and optional colour. */
function fieldModule(f, colour) {
  return {
    attributes: colour ? 3 : 0,
    evaluateBatch(xs, ys, zs, a, outF, outS) {
      for (let i = 0; i < outF.length; i++) {
        outF[i] = f(xs[i], ys[i], zs[i]);
        if (outS) colour(xs[i], ys[i], zs[i]).forEach((v, k) => { outS[k][i] = v; });
      }
    },
  };
}

/** The field that is `values` on the integer lattice 0..n-1 and trilinear between. */
function lattice(n, values) {
  const at = (i, j, k) => values[(k * n + j) * n + i];
  return fieldModule((x, y, z) => {
    const p = [x, y, z].map((c) => Math.min(n - 1, Math.max(0, c)));
    if (p.every(Number.isInteger)) return at(...p);
    const i0 = p.map((c) => Math.min(n - 2, Math.floor(c)));
    const w = p.map((c, k) => c - i0[k]);
    let sum = 0;
    for (let c = 0; c < 8; c++) {
      const b = [c & 1, (c >> 1) & 1, (c >> 2) & 1];
      sum += b.reduce((m, bit, k) => m * (bit ? w[k] : 1 - w[k]), 1) * at(i0[0] + b[0], i0[1] + b[1], i0[2] + b[2]);
    }
    return sum;
  });
}

const meshLattice = (n, values) => polygonise(lattice(n, values), { bounds: [0, 0, 0, n - 1, n - 1, n - 1], resolution: n - 1 });

/** A seeded generator of numbers in 0..1. */
function random(seed) {
  let s = seed >>> 0;
  return () => {
    s = (Math.imul(s, 1664525) + 1013904223) >>> 0;
    return s / 2 ** 32;
  };
}

const cross = (u, v) => [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];

/**
 * Asserts that `mesh` bounds a solid: indices in range, no triangle repeating a vertex or of
 * zero area, every vertex used, every edge used by exactly two triangles in opposite
 * directions, one fan of triangles around each vertex, no two vertices at one position,
 * finite values, unit normals, and a positive volume (outward). Returns the volume.
 */
function assertSolid(mesh, what) {
  const { vertexCount: n, triangleCount, indices, positions: p, normals } = mesh;
  assert.equal(indices.length, 3 * triangleCount, what);
  assert.equal(p.length, 3 * n, what);
  assert.ok(p.every(Number.isFinite) && normals.every(Number.isFinite), `${what}: a value is not finite`);
  for (let v = 0; v < n; v++) {
    const length = Math.hypot(normals[3 * v], normals[3 * v + 1], normals[3 * v + 2]);
    assert.ok(Math.abs(length - 1) < 1e-5, `${what}: normal ${v} has length ${length}`);
  }
  const next = new Map(); // directed edge a->b to the third vertex of its triangle
  const key = (a, b) => a * n + b;
  const used = new Uint8Array(n);
  let volume = 0;
  for (let t = 0; t < triangleCount; t++) {
    const tri = [indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]];
    assert.ok(tri.every((v) => v < n), `${what}: triangle ${t} uses a vertex out of range`);
    assert.ok(tri[0] !== tri[1] && tri[1] !== tri[2] && tri[0] !== tri[2], `${what}: triangle ${t} repeats a vertex`);
    const [a, b, c] = tri.map((v) => [p[3 * v], p[3 * v + 1], p[3 * v + 2]]);
    const normal = cross(b.map((x, k) => x - a[k]), c.map((x, k) => x - a[k]));
    assert.ok(Math.hypot(...normal) > 0, `${what}: triangle ${t} has no area`);
    volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6;
    for (let k = 0; k < 3; k++) {
      used[tri[k]] = 1;
      const edge = key(tri[k], tri[(k + 1) % 3]);
      assert.ok(!next.has(edge), `${what}: edge ${tri[k]}->${tri[(k + 1) % 3]} is used twice in one direction`);
      next.set(edge, tri[(k + 2) % 3]);
    }
  }
  assert.ok(used.every((u) => u), `${what}: a vertex is used by no triangle`);
  const outgoing = new Uint32Array(n);
  for (const edge of next.keys()) {
    const [a, b] = [Math.floor(edge / n), edge % n];
    assert.ok(next.has(key(b, a)), `${what}: edge ${a}->${b} has no triangle on its other side`);
    outgoing[a] += 1;
  }
  // Around vertex a, triangle (a, b, c) is followed by the triangle on edge a->c; the fan
  // from any of a's triangles must come round through all of them.
  const seen = new Uint8Array(n);
  for (const [edge, c] of next) {
    const a = Math.floor(edge / n);
    if (seen[a]) continue;
    seen[a] = 1;
    let [b, steps] = [c, 1];
    while (b !== edge % n) { b = next.get(key(a, b)); steps += 1; }
    assert.equal(steps, outgoing[a], `${what}: the triangles around vertex ${a} form more than one fan`);
  }
  const places = new Set();
  for (let v = 0; v < n; v++) places.add(`${p[3 * v]},${p[3 * v + 1]},${p[3 * v + 2]}`);
  assert.equal(places.size, n, `${what}: two vertices share a position`);
  assert.ok(triangleCount === 0 || volume > 0, `${what}: the volume is ${volume}`);
  return volume;
}

// ---- the tables ----

test('the tables: faces wind outward, edges join their corners, each edge lies on two faces', () => {
  FACE_CORNERS.forEach((c, f) => {
    const at = (k) => [k & 1, (k >> 1) & 1, (k >> 2) & 1];
    const [a, b, d] = [at(c[0]), at(c[1]), at(c[3])];
    const normal = cross(b.map((x, k) => x - a[k]), d.map((x, k) => x - a[k]));
    const want = [0, 0, 0];
    want[f >> 1] = f & 1 ? 1 : -1;
    assert.deepEqual(normal, want, `face ${f}`);
  });
  EDGE_CORNERS.forEach(([a, b], e) => {
    assert.equal(a ^ b, 1 << (e >> 2), `edge ${e} runs along its axis`);
    assert.equal(edgeOf(a, b), e);
    assert.equal(EDGE_FACES[e].toString(2).replaceAll('0', '').length, 2, `edge ${e}`);
  });
});

test('the tables: every crossing edge on exactly one loop, loops of three or more along faces', () => {
  for (let cube = 0; cube < 256; cube++) {
    for (let joined = 0; joined < 64; joined++) {
      if (joined & ~AMBIGUOUS[cube]) continue;
      const count = new Array(12).fill(0);
      for (const loop of LOOPS[64 * cube + joined]) {
        assert.ok(loop.length >= 3, `case ${cube} joined ${joined}`);
        loop.forEach((e, i) => {
          count[e] += 1;
          assert.notEqual(EDGE_FACES[e] & EDGE_FACES[loop[(i + 1) % loop.length]], 0, `case ${cube}: consecutive edges share no face`);
        });
      }
      EDGE_CORNERS.forEach(([a, b], e) => {
        assert.equal(count[e], ((cube >> a) & 1) !== ((cube >> b) & 1) ? 1 : 0, `case ${cube} joined ${joined} edge ${e}`);
      });
    }
  }
});

/** The (case, joined, loop) variants that cannot be triangulated with allowed chords. */
function stuckVariants() {
  const stuck = [];
  const at = (i, k) => [i, i * i, i * i * i][k];
  for (let cube = 0; cube < 256; cube++) {
    for (let joined = 0; joined < 64; joined++) {
      if (joined & ~AMBIGUOUS[cube]) continue;
      for (const loop of LOOPS[64 * cube + joined]) {
        const triangles = [];
        if (triangulate(loop, at, (a, b, c) => triangles.push([a, b, c]))) {
          assert.equal(triangles.length, loop.length - 2);
        } else {
          assert.equal(triangles.length, 0);
          stuck.push({ cube, joined, loop });
        }
      }
    }
  }
  return stuck;
}

test('the tables: exactly 12 nine-sided loop variants cannot be triangulated', () => {
  const stuck = stuckVariants();
  assert.equal(stuck.length, 12);
  assert.ok(stuck.every(({ loop }) => loop.length === 9));
});

test('the tables: one inside corner gives one triangle facing away from it', () => {
  const [loop, ...rest] = LOOPS[64 * 1];
  assert.equal(rest.length, 0);
  const mid = (e) => [0, 1, 2].map((k) => (((EDGE_CORNERS[e][0] >> k) & 1) + ((EDGE_CORNERS[e][1] >> k) & 1)) / 2);
  const [p, q, r] = [...loop].map(mid);
  const n = cross(q.map((x, k) => x - p[k]), r.map((x, k) => x - p[k]));
  assert.ok(n.every((c) => c > 0), `normal ${n}`);
});

// ---- the examples, beside the server ----

for (const file of examples()) {
  test(`${path.basename(file)} at 32 cells: a closed, oriented manifold with the server's triangle count`, async () => {
    const { model, params } = await loadModel(file, work);
    const mesh = polygonise(model, { params, resolution: 32 });
    assertSolid(mesh, path.basename(file));
    const server = JSON.parse(wrmr('mesh', file, '-r', '32', '-o', path.join(work, `${path.basename(file)}.stl`), '--json'));
    assert.ok(Math.abs(mesh.triangleCount - server.triangles) <= 0.1 * server.triangles,
      `${mesh.triangleCount} triangles, the server ${server.triangles}`);
    if (model.attributes >= 3) {
      assert.equal(mesh.colors?.length, 4 * mesh.vertexCount, 'a colour per vertex');
      assert.ok(mesh.colors.some((c, i) => i % 4 !== 3 && c !== mesh.colors[i % 4]), 'the colours vary');
    } else {
      assert.equal(mesh.colors, null);
    }
  });
}

test('finer meshes of examples keep the server\'s triangle count (64 cells)', async () => {
  for (const name of ['csg_colours.hf', 'rabbit.hf', 'gear.hf']) {
    const file = examples().find((f) => path.basename(f) === name);
    const { model, params } = await loadModel(file, work);
    const mesh = polygonise(model, { params, resolution: 64 });
    assertSolid(mesh, name);
    const server = JSON.parse(wrmr('mesh', file, '-r', '64', '-o', path.join(work, `${name}.stl`), '--json'));
    assert.ok(Math.abs(mesh.triangleCount - server.triangles) <= 0.1 * server.triangles,
      `${name}: ${mesh.triangleCount} triangles, the server ${server.triangles}`);
  }
});

// ---- adversarial fields ----

test('random lattice samples, exact zeros, NaN and infinities give closed manifolds', () => {
  const next = random(12345);
  const special = [0, NaN, Infinity, -Infinity, 1e30];
  for (let run = 0; run < 200; run++) {
    const values = Array.from({ length: 125 }, () => (next() < 0.5 ? 2 * next() - 1 : special[Math.floor(next() * 5)]));
    assertSolid(meshLattice(5, values), `lattice ${run}`);
  }
  // Signs alternating on the lattice: every face ambiguous.
  const checker = Array.from({ length: 216 }, (_, i) => ((i % 6) + Math.floor(i / 6) % 6 + Math.floor(i / 36)) % 2 ? 1 : -1);
  assertSolid(meshLattice(6, checker.map((v, i) => v * (1 + (i % 7) / 10))), 'checkerboard');
});

test('saddles everywhere: periodic fields shorter than a few cells stay manifold', () => {
  const f = fieldModule((x, y, z) => Math.sin(x) * Math.sin(y) * Math.sin(z));
  for (const resolution of [5, 8, 13, 29, 64]) assertSolid(polygonise(f, { bounds: [0.3, 0.3, 0.3, 20.3, 20.3, 20.3], resolution }), `sin at ${resolution}`);
  const g = fieldModule((x, y, z) => Math.sin(3 * x) + Math.sin(3.1 * y) * Math.cos(2.9 * z) - 0.2);
  assertSolid(polygonise(g, { bounds: [-3, -3, -3, 3, 2, 3], resolution: 17 }), 'mixed');
});

test('loops that cannot be triangulated get a centre vertex and stay manifold', () => {
  const next = random(99);
  let found = 0;
  for (const { cube, joined } of stuckVariants()) {
    // Corner magnitudes for which the decider chooses `joined`.
    for (let attempt = 0; attempt < 10000; attempt++) {
      const v = Array.from({ length: 8 }, (_, c) => ((cube >> c) & 1 ? 1 : -1) * (0.01 + 0.99 * next()));
      let decided = 0;
      FACE_CORNERS.forEach((k, f) => {
        if (!((AMBIGUOUS[cube] >> f) & 1)) return;
        const r = (cube >> k[0]) & 1 ? 0 : 1;
        if (v[k[r]] * v[k[r + 2]] >= v[k[r + 1]] * v[k[(r + 3) % 4]]) decided |= 1 << f;
      });
      if (decided !== joined) continue;
      const mesh = meshLattice(2, v);
      assertSolid(mesh, `case ${cube} joined ${joined}`);
      // A vertex per crossing edge of the cell, three per inside corner on the padding, and the centre.
      const crossing = EDGE_CORNERS.filter(([a, b]) => ((cube >> a) & 1) !== ((cube >> b) & 1)).length;
      const insideCorners = v.filter((x) => x > 0).length;
      assert.equal(mesh.vertexCount, crossing + 3 * insideCorners + 1, `case ${cube} joined ${joined}`);
      found += 1;
      break;
    }
  }
  assert.ok(found > 0, 'no loop needing a centre vertex was made');
});

test('empty, NaN and half-NaN fields; a box filled to its faces is capped', () => {
  for (const f of [() => -1, () => NaN]) {
    const mesh = polygonise(fieldModule(f), { bounds: [-1, -1, -1, 1, 1, 1], resolution: 16 });
    assert.equal(mesh.triangleCount, 0);
    assert.equal(mesh.vertexCount, 0);
  }
  const sphere = (x, y, z) => 5 - Math.hypot(x, y, z);
  assertSolid(polygonise(fieldModule((x, y, z) => (x > 0.3 ? NaN : sphere(x, y, z))), { bounds: [-6, -6, -6, 6, 6, 6], resolution: 32 }), 'half NaN');
  assertSolid(polygonise(fieldModule((x, y, z) => (x > 0 ? Infinity : sphere(x, y, z))), { bounds: [-6, -6, -6, 6, 6, 6], resolution: 32 }), 'half infinite');
  const full = polygonise(fieldModule(() => 1), { bounds: [0, 0, 0, 1, 2, 3], resolution: 12 });
  const volume = assertSolid(full, 'full box');
  assert.ok(Math.abs(volume - 6) < 0.01 * 6, `the full box's volume is ${volume}`);
});

// ---- accuracy ----

test('a sphere of radius 5 at 64 cells: volume within 1%, vertices on it, normals radial', () => {
  const mesh = polygonise(fieldModule((x, y, z) => 25 - x * x - y * y - z * z), { bounds: [-6, -6, -6, 6, 6, 6], resolution: 64 });
  const volume = assertSolid(mesh, 'sphere');
  const exact = (4 / 3) * Math.PI * 125;
  assert.ok(Math.abs(volume - exact) < 0.01 * exact, `volume ${volume}, not ${exact}`);
  const p = mesh.positions;
  for (let v = 0; v < mesh.vertexCount; v++) {
    const x = [p[3 * v], p[3 * v + 1], p[3 * v + 2]];
    const r = Math.hypot(...x);
    assert.ok(Math.abs(r - 5) < 1e-3 * (12 / 64), `vertex ${v} at radius ${r}`);
    const radial = x.reduce((s, c, k) => s + c * mesh.normals[3 * v + k], 0) / r;
    assert.ok(radial > 0.999, `normal ${v} is ${radial} radial`);
  }
});

test('colours come from just inside the surface: a ball\'s by hand, and never from outside', async () => {
  // The ball of client.test.mjs: red r / a at the surface, green 0.2, blue 1 - r / a.
  const source = `ball(x[3], a[1], s[3])
{
  array c[3];
  c = [0, 0, 0];
  r = sqrt(x[1]*x[1] + x[2]*x[2] + x[3]*x[3]) / a[1];
  s[1] = min(r, 1); s[2] = 0.2; s[3] = max(1 - r, 0);
  ball = hfSphere(x, c, a[1]);
}
`;
  const file = path.join(work, 'ball.hf');
  fs.writeFileSync(file, source);
  const { model } = await loadModel(file, work);
  const mesh = polygonise(model, { params: [5], resolution: 48 });
  assertSolid(mesh, 'ball');
  const p = mesh.positions;
  const cell = 20 / 48;
  for (let v = 0; v < mesh.vertexCount; v++) {
    const r = Math.hypot(p[3 * v], p[3 * v + 1], p[3 * v + 2]);
    // sampled a sixteenth of a cell inside along the (radial) gradient
    const inside = (r - cell / 16) / 5;
    const expected = [Math.min(inside, 1), 0.2, Math.max(1 - inside, 0)].map((c) => Math.round(c * 255));
    const got = Array.from(mesh.colors.subarray(4 * v, 4 * v + 3));
    expected.forEach((c, k) => assert.ok(Math.abs(got[k] - c) <= 2, `vertex ${v}: colour ${got}, not ${expected}`));
    assert.equal(mesh.colors[4 * v + 3], 255);
  }
  // Colours outside the solid are wild; none may show, even where the box cuts the solid.
  const red = fieldModule((x, y, z) => 25 - x * x - y * y - z * z, (x, y, z) => (25 - x * x - y * y - z * z >= 0 ? [1, 0, 0] : [NaN, 7, -3]));
  for (const half of [6, 4]) {
    const m = polygonise(red, { bounds: [-half, -half, -half, half, half, half], resolution: 40 });
    assertSolid(m, `red ball in ${half}`);
    for (let v = 0; v < m.vertexCount; v++) assert.deepEqual(Array.from(m.colors.subarray(4 * v, 4 * v + 4)), [255, 0, 0, 255], `vertex ${v}`);
  }
});

// ---- options and stopping ----

test('bad options are clear errors; stopping throws Stopped', () => {
  const model = fieldModule((x, y, z) => 1 - x * x - y * y - z * z);
  const bounds = [-2, -2, -2, 2, 2, 2];
  for (const resolution of [0, 1025, 2.5, NaN, undefined]) {
    assert.throws(() => polygonise(model, { bounds, resolution }), /resolution .* is not a whole number of cells from 1 to 1024/);
  }
  for (const box of [[2, 2, 2, -2, -2, -2], [-2, -2, -2, 2, -2, 2], [NaN, 0, 0, 1, 1, 1], [0, 0, 0, 1, 1, Infinity], [0, 0, 1], '-1,-1,-1,1,1,1', null]) {
    assert.throws(() => polygonise(model, { bounds: box, resolution: 8 }), /the box must be six finite numbers/);
  }
  assert.throws(() => polygonise(model, { bounds: [0, 0, 0, 1e300, 1e300, 1e300], resolution: 8 }), /too large for f32/);
  assert.throws(() => grid([1e6, 1e6, 1e6, 1e6 + 1, 1e6 + 1, 1e6 + 1], 1024), /too small for f32 coordinates/);
  assertSolid(polygonise(model, { bounds: [-0.5, -0.5, -0.5, 0.5, 0.5, 0.5], resolution: 1 }), 'one cell');
  for (const after of [0, 1, 5]) {
    let asked = 0;
    assert.throws(() => polygonise(model, { bounds, resolution: 16, shouldStop: () => asked++ >= after }), Stopped);
  }
  let asked = 0;
  polygonise(model, { bounds, resolution: 16, shouldStop: () => { asked += 1; return false; } });
  assert.ok(asked >= 16, `asked ${asked} times in 16 slabs`);
});
