// The client's polygoniser: the surface f = 0 of a model's generated JavaScript module
// (POST /api/convert, to "js") as a closed, consistently oriented manifold triangle mesh with
// normals and, where the model has three attributes, colours mapped as the server maps them.
// It runs in the mesh worker (mesh-worker.js) and in Node (tests and benchmark), so it touches
// no DOM. It is the server's marching cubes (crates/mesh/src/mc and grid), written for one thread and
// without pruning (the module has no interval evaluator, so every sample is evaluated):
//
// - Grid: cubic cells of the box's longest side over the resolution, the other axes covered by
//   as many as needed; around it one layer of padding samples, outside and never evaluated, so
//   a solid reaching the grid is closed by caps a vertex margin outside it. NaN is outside.
// - Cells: each crossing cell's surface is the loops of its faces' segments (mc-tables.js),
//   ambiguous faces decided by the asymptotic decider on the face's four samples, so the two
//   cells on a face always agree; every vertex (one per crossing grid edge) is shared by the
//   cells around its edge; loops are triangulated with chords no other cell can use, or fanned
//   around a centre vertex where none will do. So the mesh is closed, oriented and manifold
//   for any samples, by construction.
// - Vertices: REFINE_STEPS regula-falsi (Illinois) evaluations along the edge, kept a margin
//   of four f32 steps from its corners so no two coincide; normals -grad f by central
//   differences; colours s[1..3] a sixteenth of a cell inside along grad f, or at the inside
//   end of the edge's last bracket where that point is not inside, NaN to 0, clamped to 0..1,
//   sent as bytes round(255 v).
//
// Work goes z plane by z plane, each plane's samples in one evaluateBatch call over
// Float32Arrays, then the slab's vertices in a few batches; shouldStop is asked between slabs.
import { AMBIGUOUS, EDGE_CORNERS, FACE_CORNERS, LOOPS, triangulate } from './mc-tables.js';

/** Field evaluations placing each vertex along its edge. */
const REFINE_STEPS = 5;
/** The most cells along the box's longest side. */
const MAX_RESOLUTION = 1024;
/** The largest margin, in edges, vertices may need from their corners to stay apart in f32. */
const MAX_EDGE_MARGIN = 1 / 64;
const DEFAULT_BOUNDS = [-10, -10, -10, 10, 10, 10];

export class Stopped extends Error {
  constructor() { super('meshing was stopped'); this.name = 'Stopped'; }
}

/** The distance from an f32 value m >= 0 to the next one up. */
function ulp(m) {
  const f = new Float32Array([m]);
  new Uint32Array(f.buffer)[0] += 1;
  return f[0] - m;
}

/**
 * The grid of a box at a resolution, as the server makes it: { cell, points (padded counts per
 * axis), coords (the padded points' f32 coordinates per axis), margin (in edges) }.
 */
export function grid(bounds, resolution) {
  if (!Number.isInteger(resolution) || resolution < 1 || resolution > MAX_RESOLUTION) {
    throw new RangeError(`resolution ${resolution} is not a whole number of cells from 1 to ${MAX_RESOLUTION}`);
  }
  const size = [0, 1, 2].map((k) => bounds?.[k + 3] - bounds?.[k]);
  if (!Array.isArray(bounds) || bounds.length !== 6 || !bounds.every(Number.isFinite) || !size.every((s) => s > 0 && Number.isFinite(s))) {
    throw new RangeError('the box must be six finite numbers, each minimum below its maximum');
  }
  const longest = Math.max(...size);
  const cell = longest / resolution;
  // The tolerance keeps rounding in the ratio from adding a cell.
  const points = size.map((s) => Math.max(1, Math.ceil((s / longest) * resolution * (1 - 1e-12))) + 3);
  const coords = points.map((n, k) => Float32Array.from({ length: n }, (_, p) => bounds[k] + (p - 1) * cell));
  const magnitude = Math.max(...coords.map((c) => Math.max(Math.abs(c[0]), Math.abs(c[c.length - 1]))));
  if (!Number.isFinite(magnitude)) throw new RangeError('the box is too large for f32 coordinates');
  const margin = (4 * ulp(magnitude)) / cell;
  if (margin > MAX_EDGE_MARGIN) {
    throw new RangeError(`cells of ${cell} are too small for f32 coordinates of magnitude ${magnitude}: lower the resolution or move the box nearer the origin`);
  }
  return { cell, points, coords, margin };
}

/** The model's values (and colours) at batches of points. */
class Evaluator {
  constructor(model, params) {
    this.model = model;
    this.params = params;
    this.coloured = model.attributes >= 3;
  }

  /** f at the first n points (Float32Arrays). */
  values(xs, ys, zs, n) {
    const f = new Float32Array(n);
    if (n) this.model.evaluateBatch(xs.subarray(0, n), ys.subarray(0, n), zs.subarray(0, n), this.params, f);
    return f;
  }

  /** { f, s } at the first n points, s the model's attributes, each a Float32Array. */
  withAttributes(xs, ys, zs, n) {
    const f = new Float32Array(n);
    const s = Array.from({ length: this.model.attributes }, () => new Float32Array(n));
    if (n) this.model.evaluateBatch(xs.subarray(0, n), ys.subarray(0, n), zs.subarray(0, n), this.params, f, s);
    return { f, s };
  }

  /** grad f at n points by central differences h apart, as 3n numbers. */
  gradients(xs, ys, zs, n, h) {
    // Six copies of the points, copy 2a + s moved by +h (s = 0) or -h (s = 1) along axis a.
    const moved = [xs, ys, zs].map(() => new Float32Array(6 * n));
    for (let copy = 0; copy < 6; copy++) {
      const axis = copy >> 1;
      const offset = copy & 1 ? -h : h;
      [xs, ys, zs].forEach((c, k) => {
        const out = moved[k];
        for (let i = 0; i < n; i++) out[copy * n + i] = k === axis ? c[i] + offset : c[i];
      });
    }
    const v = this.values(moved[0], moved[1], moved[2], 6 * n);
    const g = new Float64Array(3 * n);
    for (let i = 0; i < n; i++) {
      for (let a = 0; a < 3; a++) {
        const [p, q] = [2 * a * n + i, (2 * a + 1) * n + i];
        // Divided by the spacing the f32 coordinates really have.
        g[3 * i + a] = (v[p] - v[q]) / (moved[a][p] - moved[a][q]);
      }
    }
    return g;
  }
}

/** Growable typed-array storage of the mesh's vertices and triangles. */
class Growing {
  constructor(Type, width) { this.Type = Type; this.width = width; this.data = new Type(1024 * width); this.count = 0; }
  /** Makes room for n more items and returns the index of the first. */
  add(n) {
    const need = (this.count + n) * this.width;
    if (need > this.data.length) {
      const data = new this.Type(Math.max(need, 2 * this.data.length));
      data.set(this.data);
      this.data = data;
    }
    this.count += n;
    return this.count - n;
  }
  /** The items so far, in an array of their own. */
  done() { return this.data.slice(0, this.count * this.width); }
}

const normalised = (x, y, z) => {
  const length = Math.hypot(x, y, z);
  return length > 0 && Number.isFinite(length) ? [x / length, y / length, z / length] : null;
};
const colourValue = (v) => (Number.isNaN(v) ? 0 : Math.min(1, Math.max(0, v)));

/**
 * The crossing edges of a slab, each to become a vertex: from its inside corner a to its
 * outside corner (coordinate b on the edge's axis), with f at both, and whether the outside
 * corner is padding (then the vertex closes the solid at the grid's face).
 */
class Jobs {
  constructor() { this.a = []; this.axis = []; this.b = []; this.fIn = []; this.fOut = []; this.padding = []; }
  get count() { return this.axis.length; }
  clear() { for (const list of Object.values(this)) list.length = 0; }
  /** An edge from point (x, y, z) to the next point along `axis`, f = va and vb at its ends. */
  push(va, vb, x, y, z, axis, b, padding) {
    const aInside = va >= 0;
    const start = axis === 0 ? x : axis === 1 ? y : z;
    const a = aInside ? start : b;
    this.a.push(axis === 0 ? a : x, axis === 1 ? a : y, axis === 2 ? a : z);
    this.axis.push(axis);
    this.b.push(aInside ? b : start);
    this.fIn.push(aInside ? va : vb);
    this.fOut.push(aInside ? vb : va);
    this.padding.push(padding);
  }
  /** Coordinate k of job j's point t along its edge from the inside corner, in f32. */
  at(j, t, k) {
    const a = this.a[3 * j + k];
    return k === this.axis[j] ? Math.fround(a + t * (this.b[j] - a)) : a;
  }
}

/**
 * Places the vertices of `jobs` by Illinois steps and appends them, with normals and colours,
 * to `vertices`; their ids follow on from the vertices before, in job order.
 */
function place(ev, g, jobs, vertices) {
  const n = jobs.count;
  const first = vertices.positions.add(n);
  vertices.normals.add(n);
  const P = vertices.positions.data;
  const N = vertices.normals.data;
  const inner = [];
  for (let j = 0; j < n; j++) {
    // Every vertex starts as a padding one: the margin out from its inside corner, normal
    // along the edge outwards; the inner ones are placed below.
    for (let k = 0; k < 3; k++) {
      P[3 * (first + j) + k] = jobs.at(j, g.margin, k);
      N[3 * (first + j) + k] = k === jobs.axis[j] ? Math.sign(jobs.b[j] - jobs.a[3 * j + k]) : 0;
    }
    if (!jobs.padding[j]) inner.push(j);
  }
  const m = inner.length;
  // The brackets tIn..tOut along the edges, with f at their ends, and the end moved last
  // (+1 inside, -1 outside) for the Illinois halving.
  const tIn = new Float64Array(m);
  const tOut = new Float64Array(m).fill(1);
  const fIn = Float64Array.from(inner, (j) => jobs.fIn[j]);
  const fOut = Float64Array.from(inner, (j) => jobs.fOut[j]);
  const last = new Int8Array(m);
  const estimate = (i) => (Number.isFinite(fIn[i]) && Number.isFinite(fOut[i]) && fIn[i] - fOut[i] > 0
    ? Math.min(tOut[i], Math.max(tIn[i], tIn[i] + ((tOut[i] - tIn[i]) * fIn[i]) / (fIn[i] - fOut[i])))
    : 0.5 * (tIn[i] + tOut[i]));
  const xyz = [0, 1, 2].map((k) => Float32Array.from(inner, (j) => jobs.a[3 * j + k]));
  const moveTo = (i, t) => { const j = inner[i]; xyz[jobs.axis[j]][i] = jobs.at(j, t, jobs.axis[j]); };
  const ts = new Float64Array(m);
  for (let step = 0; step < REFINE_STEPS; step++) {
    for (let i = 0; i < m; i++) {
      const t = estimate(i);
      ts[i] = t > tIn[i] && t < tOut[i] ? t : 0.5 * (tIn[i] + tOut[i]); // strictly inside
      moveTo(i, ts[i]);
    }
    const f = ev.values(xyz[0], xyz[1], xyz[2], m);
    for (let i = 0; i < m; i++) {
      if (f[i] >= 0) {
        if (last[i] === 1) fOut[i] *= 0.5;
        tIn[i] = ts[i]; fIn[i] = f[i]; last[i] = 1;
      } else {
        if (last[i] === -1) fIn[i] *= 0.5;
        tOut[i] = ts[i]; fOut[i] = f[i]; last[i] = -1;
      }
    }
  }
  for (let i = 0; i < m; i++) {
    moveTo(i, Math.min(1 - g.margin, Math.max(g.margin, estimate(i))));
    for (let k = 0; k < 3; k++) P[3 * (first + inner[i]) + k] = xyz[k][i];
  }
  const grad = ev.gradients(xyz[0], xyz[1], xyz[2], m, g.cell / 8);
  for (let i = 0; i < m; i++) {
    const normal = normalised(-grad[3 * i], -grad[3 * i + 1], -grad[3 * i + 2]);
    if (normal) N.set(normal, 3 * (first + inner[i]));
  }
  if (ev.coloured) colour(ev, g, jobs, inner, tIn, first, vertices);
}

/**
 * Colours the vertices `first..` of `jobs`: a sixteenth of a cell inside along grad f, or at
 * the bracket's inside end (tIn) where that point is not inside; padding vertices take the
 * colour of their inside corner.
 */
function colour(ev, g, jobs, inner, tIn, first, vertices) {
  const n = jobs.count;
  const P = vertices.positions.data;
  const N = vertices.normals.data;
  vertices.colours.add(n);
  const C = vertices.colours.data;
  const depth = g.cell / 16;
  const xyz = [0, 1, 2].map(() => new Float32Array(n));
  let slot = 0;
  const sampled = new Int32Array(n); // the slot each job's first colour sample is in
  for (const j of inner) {
    for (let k = 0; k < 3; k++) xyz[k][slot] = P[3 * (first + j) + k] - N[3 * (first + j) + k] * depth;
    sampled[j] = slot++;
  }
  for (let j = 0; j < n; j++) {
    if (!jobs.padding[j]) continue;
    for (let k = 0; k < 3; k++) xyz[k][slot] = jobs.a[3 * j + k];
    sampled[j] = slot++;
  }
  const { f, s } = ev.withAttributes(xyz[0], xyz[1], xyz[2], n);
  const retry = inner.map((j, i) => [j, i]).filter(([j]) => !(f[sampled[j]] >= 0));
  retry.forEach(([j, i], r) => { for (let k = 0; k < 3; k++) xyz[k][r] = jobs.at(j, tIn[i], k); });
  const again = ev.withAttributes(xyz[0], xyz[1], xyz[2], retry.length);
  for (let j = 0; j < n; j++) for (let k = 0; k < 3; k++) C[3 * (first + j) + k] = colourValue(s[k][sampled[j]]);
  retry.forEach(([j], r) => { for (let k = 0; k < 3; k++) C[3 * (first + j) + k] = colourValue(again.s[k][r]); });
}

/** One padded z plane of samples: f (NaN on the padding) and which points are inside. */
class Plane {
  constructor(size) { this.f = new Float32Array(size).fill(NaN); this.inside = new Uint8Array(size); }
}

/** Samples the planes of a grid, one evaluateBatch call each. */
function planeSampler(ev, g) {
  const [W, H] = g.points;
  // The x and y coordinates of a plane's evaluated points, the same for every plane.
  const n = (W - 2) * (H - 2);
  const [xs, ys, zs] = [0, 1, 2].map(() => new Float32Array(n));
  for (let j = 1, i = 0; j < H - 1; j++) {
    for (let x = 1; x < W - 1; x++, i++) { xs[i] = g.coords[0][x]; ys[i] = g.coords[1][j]; }
  }
  /** Fills `plane` with plane z's samples, or with the padding's outside for z = 0 or the last. */
  return (z, plane) => {
    plane.f.fill(NaN);
    plane.inside.fill(0);
    if (z === 0 || z === g.points[2] - 1) return;
    zs.fill(g.coords[2][z]);
    const f = ev.values(xs, ys, zs, n);
    const { f: values, inside } = plane;
    for (let j = 1, i = 0; j < H - 1; j++) {
      for (let x = 1, p = j * W + 1; x < W - 1; x++, i++, p++) {
        values[p] = f[i];
        inside[p] = f[i] >= 0 ? 1 : 0;
      }
    }
  };
}

/** Vertex ids of the crossing edges by their lower point: a plane's x and y edges. */
class EdgeIds {
  constructor(size) { this.x = new Int32Array(size); this.y = new Int32Array(size); }
}

/**
 * The new vertices of the slab from plane z (lo) to z + 1 (hi), as jobs: its z edges, their ids
 * into zIds, then hi's x and y edges, their ids into hiIds; ids count on from `first`.
 */
function slabJobs(g, lo, hi, z, zIds, hiIds, first, jobs) {
  const [W, H, D] = g.points;
  const [X, Y, Z] = g.coords;
  jobs.clear();
  const zPadding = z === 0 || z + 1 === D - 1;
  for (let y = 0, p = 0; y < H; y++) {
    for (let x = 0; x < W; x++, p++) {
      if (lo.inside[p] === hi.inside[p]) continue;
      zIds[p] = first + jobs.count;
      jobs.push(lo.f[p], hi.f[p], X[x], Y[y], Z[z], 2, Z[z + 1], zPadding);
    }
  }
  const { f, inside } = hi;
  for (let y = 0, p = 0; y < H; y++) {
    const yPadding = y === 0 || y + 1 === H - 1;
    for (let x = 0; x < W; x++, p++) {
      if (x + 1 < W && inside[p] !== inside[p + 1]) {
        hiIds.x[p] = first + jobs.count;
        jobs.push(f[p], f[p + 1], X[x], Y[y], Z[z + 1], 0, X[x + 1], x === 0 || x + 1 === W - 1);
      }
      if (y + 1 < H && inside[p] !== inside[p + W]) {
        hiIds.y[p] = first + jobs.count;
        jobs.push(f[p], f[p + W], X[x], Y[y], Z[z + 1], 1, Y[y + 1], yPadding);
      }
    }
  }
}

/**
 * Meshes the crossing cells of the slab between planes lo and hi, given its vertices' ids:
 * decides their ambiguous faces, and triangulates their loops into `triangles`, or lists the
 * loops that need a centre vertex in `stuck`.
 */
function slabCells(g, lo, hi, ids, vertices, triangles, stuck) {
  const [W, H] = g.points;
  const [L, U] = [lo.inside, hi.inside];
  const offset = [0, 1, W, W + 1];
  const edgeOffset = EDGE_CORNERS.map(([c]) => offset[c & 3]);
  const edgeIds = EDGE_CORNERS.map(([c], e) => (e >> 2 === 2 ? ids.z : (c >> 2 ? ids.hi : ids.lo)[e >> 2 ? 'y' : 'x']));
  const loop = new Int32Array(12); // the vertex ids of one loop
  const at = (i, k) => vertices.positions.data[3 * loop[i] + k];
  const emit = (a, b, c) => {
    const t = 3 * triangles.add(1);
    triangles.data[t] = loop[a]; triangles.data[t + 1] = loop[b]; triangles.data[t + 2] = loop[c];
  };
  for (let y = 0; y + 1 < H; y++) {
    for (let x = 0, p = y * W; x + 1 < W; x++, p++) {
      const cube = L[p] | (L[p + 1] << 1) | (L[p + W] << 2) | (L[p + W + 1] << 3)
        | (U[p] << 4) | (U[p + 1] << 5) | (U[p + W] << 6) | (U[p + W + 1] << 7);
      if (cube === 0 || cube === 255) continue;
      const ambiguous = AMBIGUOUS[cube];
      let joined = 0;
      for (let face = 0; ambiguous >> face; face++) {
        if (!((ambiguous >> face) & 1)) continue;
        // The asymptotic decider: the inside corners join across the face where the bilinear
        // saddle is inside, that is where f_a f_c >= f_b f_d, a an inside corner.
        const k = FACE_CORNERS[face];
        const r = (cube >> k[0]) & 1 ? 0 : 1;
        const v = (c) => (c >> 2 ? hi : lo).f[p + offset[c & 3]];
        if (v(k[r]) * v(k[r + 2]) >= v(k[r + 1]) * v(k[(r + 3) % 4])) joined |= 1 << face;
      }
      for (const edges of LOOPS[64 * cube + joined]) {
        for (let i = 0; i < edges.length; i++) loop[i] = edgeIds[edges[i]][p + edgeOffset[edges[i]]];
        if (!triangulate(edges, at, emit)) stuck.push(Array.from(loop.subarray(0, edges.length)));
      }
    }
  }
}

/**
 * The mesh of `model` (a module from /api/convert) with parameters `params` over `bounds` at
 * `resolution` cells along the longest side: { vertexCount, triangleCount, bounds, positions,
 * normals, colors (RGBA bytes, or null), indices }, the shape api.mesh() decodes.
 * `shouldStop()` is asked between slabs of cells; when it says yes, Stopped is thrown. Bad
 * options throw a RangeError that says what is wrong.
 */
export function polygonise(model, { params = [], bounds = DEFAULT_BOUNDS, resolution, shouldStop = () => false }) {
  const g = grid(bounds, resolution);
  const size = g.points[0] * g.points[1];
  const ev = new Evaluator(model, params);
  const vertices = {
    positions: new Growing(Float32Array, 3),
    normals: new Growing(Float32Array, 3),
    colours: new Growing(Float32Array, 3),
  };
  const triangles = new Growing(Uint32Array, 3);
  const stuck = []; // the vertex ids of loops that need a centre vertex
  const sample = planeSampler(ev, g);
  const planes = [new Plane(size), new Plane(size)];
  const ids = { lo: new EdgeIds(size), hi: new EdgeIds(size), z: new Int32Array(size) };
  const jobs = new Jobs();
  sample(0, planes[0]); // the padding: no edges cross it
  for (let z = 0; z + 1 < g.points[2]; z++) {
    if (shouldStop()) throw new Stopped();
    const [lo, hi] = planes;
    sample(z + 1, hi);
    slabJobs(g, lo, hi, z, ids.z, ids.hi, vertices.positions.count, jobs);
    place(ev, g, jobs, vertices);
    slabCells(g, lo, hi, ids, vertices, triangles, stuck);
    planes.reverse();
    [ids.lo, ids.hi] = [ids.hi, ids.lo];
  }
  if (shouldStop()) throw new Stopped();
  addCentres(ev, g, stuck, vertices, triangles);

  const count = vertices.positions.count;
  const positions = vertices.positions.done();
  const box = [Infinity, Infinity, Infinity, -Infinity, -Infinity, -Infinity];
  for (let i = 0; i < positions.length; i++) {
    box[i % 3] = Math.min(box[i % 3], positions[i]);
    box[3 + (i % 3)] = Math.max(box[3 + (i % 3)], positions[i]);
  }
  let colors = null;
  if (ev.coloured) {
    const rgb = vertices.colours.data;
    colors = new Uint8Array(4 * count);
    for (let v = 0; v < count; v++) {
      for (let k = 0; k < 3; k++) colors[4 * v + k] = Math.round(rgb[3 * v + k] * 255);
      colors[4 * v + 3] = 255;
    }
  }
  return {
    vertexCount: count,
    triangleCount: triangles.count,
    bounds: count ? box : [0, 0, 0, 0, 0, 0],
    positions,
    normals: vertices.normals.done(),
    colors,
    indices: triangles.done(),
  };
}

/**
 * Gives each stuck loop a centre vertex and fans the loop around it: at the loop's centroid,
 * moved onto the surface by Newton steps kept within the loop's bounding box, with the
 * gradient's normal (else the loop's mean normal) and the loop's mean colour.
 */
function addCentres(ev, g, stuck, vertices, triangles) {
  const n = stuck.length;
  if (!n) return;
  const P = vertices.positions.data;
  const mean = (data, loop, k) => loop.reduce((sum, v) => sum + data[3 * v + k], 0) / loop.length;
  const xyz = [0, 1, 2].map((k) => Float32Array.from(stuck, (loop) => mean(P, loop, k)));
  const lowest = [0, 1, 2].map((k) => stuck.map((loop) => Math.min(...loop.map((v) => P[3 * v + k]))));
  const highest = [0, 1, 2].map((k) => stuck.map((loop) => Math.max(...loop.map((v) => P[3 * v + k]))));
  let grad;
  for (let newton = 0; ; newton++) {
    grad = ev.gradients(xyz[0], xyz[1], xyz[2], n, g.cell / 8);
    if (newton === REFINE_STEPS) break;
    const f = ev.values(xyz[0], xyz[1], xyz[2], n);
    for (let i = 0; i < n; i++) {
      const step = f[i] / (grad[3 * i] ** 2 + grad[3 * i + 1] ** 2 + grad[3 * i + 2] ** 2);
      if (!Number.isFinite(step)) continue;
      for (let k = 0; k < 3; k++) xyz[k][i] = Math.min(highest[k][i], Math.max(lowest[k][i], xyz[k][i] - step * grad[3 * i + k]));
    }
  }
  const first = vertices.positions.add(n);
  vertices.normals.add(n);
  if (ev.coloured) vertices.colours.add(n);
  stuck.forEach((loop, i) => {
    const v = first + i;
    for (let k = 0; k < 3; k++) vertices.positions.data[3 * v + k] = xyz[k][i];
    const N = vertices.normals.data;
    const normal = normalised(-grad[3 * i], -grad[3 * i + 1], -grad[3 * i + 2])
      ?? normalised(mean(N, loop, 0), mean(N, loop, 1), mean(N, loop, 2)) ?? [0, 0, 1];
    N.set(normal, 3 * v);
    if (ev.coloured) for (let k = 0; k < 3; k++) vertices.colours.data[3 * v + k] = mean(vertices.colours.data, loop, k);
    loop.forEach((id, j) => {
      const t = 3 * triangles.add(1);
      triangles.data.set([v, id, loop[(j + 1) % loop.length]], t);
    });
  });
}
