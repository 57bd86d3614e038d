// The client's polygoniser: the surface f = 0 of a model's generated JavaScript module
// (POST /api/convert, to "js") as a closed, consistently oriented triangle mesh with normals
// and, where the model has three attributes, colours mapped as the server maps them. It runs
// in the mesh worker (mesh-worker.js) and in Node (the benchmark), so it touches no DOM.
//
// Scheme: marching tetrahedra over a grid of cubic cells, each cube cut into the six
// tetrahedra of Kuhn's triangulation (corner 0 to corner 7 along the three axes in every
// order). Every cube is cut the same way, so neighbouring cubes cut their shared face along
// the same diagonal, and every tetrahedron edge runs from a corner u to a corner v with u's
// offset bits a subset of v's: one vertex per crossed grid edge, shared by every tetrahedron
// around it, and each tetrahedron face's segment is used by the two tetrahedra on that face
// in opposite directions. The mesh is therefore closed and oriented for any samples, with
// none of marching cubes' ambiguous faces. The grid is padded by one layer of samples that
// count as outside, so a solid reaching the box is closed by caps just outside it.
//
// As on the server (crates/mesh/src/mc.rs): the cells are cubes of the box's longest side
// over the resolution, NaN is outside, vertices are placed by a few regula-falsi (Illinois)
// steps and kept a margin from the corners, normals are -grad f, and colours are s[1..3]
// a sixteenth of a cell inside the surface (or at the edge's inside end where that point is
// not inside), NaN to 0, clamped to 0..1, as bytes round(255 v).

/** Field evaluations placing each vertex along its edge. */
const REFINE_STEPS = 4;
/** How close to a corner a vertex may come, as a fraction of its edge. */
const MARGIN = 1e-4;
/** Points per evaluateBatch call while refining, and between looks at shouldStop. */
const BATCH = 16384;

export class Stopped extends Error {
  constructor() { super('meshing was stopped'); this.name = 'Stopped'; }
}

// ---- the tables: for each of the 256 cube cases, its triangles as corner pairs (u, v) ----

const KUHN = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]].map(([a, b]) => {
  const first = 1 << a;
  return [0, first, first | (1 << b), 7];
});
const corner = (c) => [c & 1, (c >> 1) & 1, (c >> 2) & 1];

/** The triangles of one tetrahedron (4 corner ids) for which of its corners are inside. */
function tetrahedronTriangles(tet, inside) {
  const ins = tet.filter((_, i) => inside[i]);
  const outs = tet.filter((_, i) => !inside[i]);
  if (!ins.length || !outs.length) return [];
  const edge = (a, b) => (a < b ? [a, b] : [b, a]);
  let polygon;
  if (ins.length === 1) polygon = outs.map((o) => edge(ins[0], o));
  else if (outs.length === 1) polygon = ins.map((i) => edge(i, outs[0]));
  else polygon = [edge(ins[0], outs[0]), edge(ins[0], outs[1]), edge(ins[1], outs[1]), edge(ins[1], outs[0])];
  // Orient at the edges' midpoints, where every piece is a plane between the inside and the
  // outside corners: the normal points from the inside corners' mean to the outside ones'.
  const mid = ([a, b]) => corner(a).map((x, k) => (x + corner(b)[k]) / 2);
  const mean = (cs) => [0, 1, 2].map((k) => cs.reduce((s, c) => s + corner(c)[k], 0) / cs.length);
  const [p, q, r] = polygon.slice(0, 3).map(mid);
  const u = q.map((x, k) => x - p[k]);
  const v = r.map((x, k) => x - p[k]);
  const n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
  const [mi, mo] = [mean(ins), mean(outs)];
  if (n.reduce((s, x, k) => s + x * (mo[k] - mi[k]), 0) < 0) polygon.reverse();
  const triangles = [[polygon[0], polygon[1], polygon[2]]];
  if (polygon.length === 4) triangles.push([polygon[0], polygon[2], polygon[3]]);
  return triangles;
}

/** CASES[c] lists corner pairs, two numbers per triangle vertex, for cube case c. */
const CASES = Array.from({ length: 256 }, (_, c) => {
  const pairs = [];
  for (const tet of KUHN) {
    for (const triangle of tetrahedronTriangles(tet, tet.map((k) => (c >> k) & 1))) {
      for (const [a, b] of triangle) pairs.push(a, b);
    }
  }
  return Int8Array.from(pairs);
});

// ---- the grid ----

/** The cells of a box: cubes of its longest side over `resolution`, as the server makes them. */
function grid(bounds, resolution) {
  const lo = bounds.slice(0, 3);
  const size = [0, 1, 2].map((k) => bounds[k + 3] - lo[k]);
  const cell = Math.max(...size) / resolution;
  const cells = size.map((s) => Math.max(1, Math.ceil(s / cell - 1e-9)));
  return { lo, cell, cells };
}

/**
 * The mesh of `model` (a module from /api/convert) with parameters `params` over `bounds` at
 * `resolution` cells along the longest side: { vertexCount, triangleCount, bounds, positions,
 * normals, colors (RGBA bytes, or null), indices }, the shape api.mesh() decodes.
 * `shouldStop()` is asked between pieces of work; when it says yes, Stopped is thrown.
 */
export function polygonise(model, { params = [], bounds = [-10, -10, -10, 10, 10, 10], resolution, shouldStop = () => false }) {
  const { lo, cell, cells } = grid(bounds, resolution);
  const coloured = model.attributes >= 3;
  // Padded point counts: real points 0..cells[k] sit at padded 1..cells[k] + 1.
  const W = cells[0] + 3;
  const H = cells[1] + 3;
  const D = cells[2] + 3;
  const plane = W * H;
  const coordinate = (k, padded) => lo[k] + (padded - 1) * cell;

  // Samples of one padded z plane; the padding reads -Infinity (outside).
  const xs = new Float32Array(plane);
  const ys = new Float32Array(plane);
  const zs = new Float32Array(plane);
  const sample = (kk, out) => {
    out.fill(-Infinity);
    if (kk < 1 || kk > cells[2] + 1) return;
    let n = 0;
    const z = coordinate(2, kk);
    for (let j = 1; j <= cells[1] + 1; j++) {
      for (let i = 1; i <= cells[0] + 1; i++) {
        xs[n] = coordinate(0, i); ys[n] = coordinate(1, j); zs[n] = z; n++;
      }
    }
    const values = new Float32Array(n);
    model.evaluateBatch(xs.subarray(0, n), ys.subarray(0, n), zs.subarray(0, n), params, values);
    n = 0;
    for (let j = 1; j <= cells[1] + 1; j++) {
      for (let i = 1; i <= cells[0] + 1; i++) out[j * W + i] = values[n++];
    }
  };

  // Vertices: the edge each lies on (inside end, direction to the outside end), and whether
  // the outside end is padding (then it is not refined).
  const edges = { origin: [], dir: [], fIn: [], fOut: [], capped: [] };
  const triangles = [];
  let planes = [new Float32Array(plane), new Float32Array(plane)];
  let ids = [new Int32Array(7 * plane).fill(-1), new Int32Array(7 * plane).fill(-1)];
  sample(0, planes[0]);
  const offsets = Array.from({ length: 8 }, (_, c) => (c & 1) + ((c >> 1) & 1) * W);

  for (let kk = 0; kk < D - 1; kk++) {
    if (shouldStop()) throw new Stopped();
    sample(kk + 1, planes[1]);
    ids[1].fill(-1);
    for (let j = 0; j < H - 1; j++) {
      for (let i = 0; i < W - 1; i++) {
        const base = j * W + i;
        let c = 0;
        for (let k = 0; k < 8; k++) if (planes[k >> 2][base + offsets[k & 3]] >= 0) c |= 1 << k;
        const pairs = CASES[c];
        for (let e = 0; e < pairs.length; e += 2) {
          const u = pairs[e];
          const v = pairs[e + 1];
          const d = u ^ v;
          const at = base + offsets[u & 3];
          const slot = 7 * at + d - 1;
          const table = ids[u >> 2];
          let id = table[slot];
          if (id < 0) {
            id = table[slot] = edges.fIn.length;
            const fu = planes[u >> 2][at];
            const fv = planes[v >> 2][base + offsets[v & 3]];
            const uInside = fu >= 0;
            const [ci, cj, ck] = [i + (u & 1), j + ((u >> 1) & 1), kk + (u >> 2)];
            const sign = uInside ? 1 : -1;
            const start = uInside ? [ci, cj, ck] : [ci + (d & 1), cj + ((d >> 1) & 1), ck + (d >> 2)];
            edges.origin.push(...start.map((p, k) => coordinate(k, p)));
            edges.dir.push((d & 1) * sign * cell, ((d >> 1) & 1) * sign * cell, (d >> 2) * sign * cell);
            edges.fIn.push(uInside ? fu : fv);
            edges.fOut.push(uInside ? fv : fu);
            edges.capped.push((uInside ? fv : fu) === -Infinity);
          }
          triangles.push(id);
        }
      }
    }
    planes = [planes[1], planes[0]];
    ids = [ids[1], ids[0]];
  }

  const count = edges.fIn.length;
  const positions = new Float32Array(3 * count);
  const normals = new Float32Array(3 * count);
  const tIn = new Float64Array(count);
  place(model, params, edges, positions, tIn, shouldStop);
  orient(model, params, edges, positions, normals, cell, shouldStop);
  const colors = coloured ? colour(model, params, edges, positions, normals, tIn, cell, shouldStop) : null;

  const box = [Infinity, Infinity, Infinity, -Infinity, -Infinity, -Infinity];
  for (let i = 0; i < positions.length; i++) {
    box[i % 3] = Math.min(box[i % 3], positions[i]);
    box[3 + (i % 3)] = Math.max(box[3 + (i % 3)], positions[i]);
  }
  return {
    vertexCount: count,
    triangleCount: triangles.length / 3,
    bounds: count ? box : [0, 0, 0, 0, 0, 0],
    positions,
    normals,
    colors,
    indices: Uint32Array.from(triangles),
  };
}

/** Runs `work(from, to)` over 0..count in batches, stopping when asked. */
function batches(count, shouldStop, work) {
  for (let from = 0; from < count; from += BATCH) {
    if (shouldStop()) throw new Stopped();
    work(from, Math.min(count, from + BATCH));
  }
}

/** Points origin + t dir of vertices from..to into xs, ys, zs. */
function pointsAt(edges, from, to, t, xs, ys, zs) {
  for (let i = from; i < to; i++) {
    const o = 3 * i;
    xs[i - from] = edges.origin[o] + t(i) * edges.dir[o];
    ys[i - from] = edges.origin[o + 1] + t(i) * edges.dir[o + 1];
    zs[i - from] = edges.origin[o + 2] + t(i) * edges.dir[o + 2];
  }
}

const clampT = (t) => Math.min(1 - MARGIN, Math.max(MARGIN, t));

/** Places each vertex on its edge by Illinois steps; tIn gets the bracket's inside end. */
function place(model, params, edges, positions, tIn, shouldStop) {
  const xs = new Float32Array(BATCH);
  const ys = new Float32Array(BATCH);
  const zs = new Float32Array(BATCH);
  const values = new Float32Array(BATCH);
  batches(edges.fIn.length, shouldStop, (from, to) => {
    const n = to - from;
    const a = new Float64Array(n); // the inside end of the bracket, 0 at the start
    const b = new Float64Array(n).fill(1);
    const fa = Float64Array.from(edges.fIn.slice(from, to));
    const fb = Float64Array.from(edges.fOut.slice(from, to));
    const moved = new Int8Array(n); // which end the last step moved: +1 inside, -1 outside
    const guess = (i) => {
      const [ta, tb, va, vb] = [a[i], b[i], fa[i], fb[i]];
      const t = Number.isFinite(vb) && va - vb > 0 ? ta + (tb - ta) * (va / (va - vb)) : 0.5 * (ta + tb);
      return clampT(t);
    };
    const t = new Float64Array(n);
    for (let step = 0; step < REFINE_STEPS; step++) {
      for (let i = 0; i < n; i++) t[i] = guess(i);
      pointsAt(edges, from, to, (i) => t[i - from], xs, ys, zs);
      model.evaluateBatch(xs.subarray(0, n), ys.subarray(0, n), zs.subarray(0, n), params, values.subarray(0, n));
      for (let i = 0; i < n; i++) {
        if (edges.capped[from + i]) continue;
        const v = values[i];
        if (v >= 0) {
          a[i] = t[i]; fa[i] = v;
          if (moved[i] === 1) fb[i] *= 0.5; // Illinois: the stale end's weight halves
          moved[i] = 1;
        } else {
          b[i] = t[i]; fb[i] = v;
          if (moved[i] === -1) fa[i] *= 0.5;
          moved[i] = -1;
        }
      }
    }
    for (let i = 0; i < n; i++) {
      const capped = edges.capped[from + i];
      const final = capped ? MARGIN : guess(i);
      tIn[from + i] = capped ? 0 : a[i];
      const o = 3 * (from + i);
      for (let k = 0; k < 3; k++) positions[o + k] = edges.origin[o + k] + final * edges.dir[o + k];
    }
  });
}

/** Normals: -grad f by central differences, or the edge's direction where that fails. */
function orient(model, params, edges, positions, normals, cell, shouldStop) {
  const h = cell / 16;
  const coords = [0, 1, 2].map(() => new Float32Array(6 * BATCH));
  const values = new Float32Array(6 * BATCH);
  batches(edges.fIn.length, shouldStop, (from, to) => {
    const n = to - from;
    for (let i = 0; i < n; i++) {
      for (let s = 0; s < 6; s++) {
        for (let k = 0; k < 3; k++) {
          const offset = k === s >> 1 ? (s & 1 ? -h : h) : 0;
          coords[k][6 * i + s] = positions[3 * (from + i) + k] + offset;
        }
      }
    }
    model.evaluateBatch(coords[0].subarray(0, 6 * n), coords[1].subarray(0, 6 * n), coords[2].subarray(0, 6 * n), params, values.subarray(0, 6 * n));
    for (let i = 0; i < n; i++) {
      const g = [0, 1, 2].map((k) => values[6 * i + 2 * k] - values[6 * i + 2 * k + 1]);
      let length = Math.hypot(...g);
      const o = 3 * (from + i);
      if (!(length > 0) || !Number.isFinite(length) || edges.capped[from + i]) {
        // the outward edge direction: from the inside end to the outside one
        for (let k = 0; k < 3; k++) g[k] = -edges.dir[o + k];
        length = Math.hypot(...g);
      }
      for (let k = 0; k < 3; k++) normals[o + k] = -g[k] / length;
    }
  });
}

const byte = (v) => (Number.isNaN(v) ? 0 : Math.round(Math.min(1, Math.max(0, v)) * 255));

/** RGBA bytes: s[1..3] a sixteenth of a cell inside, or at the edge's inside end. */
function colour(model, params, edges, positions, normals, tIn, cell, shouldStop) {
  const count = edges.fIn.length;
  const colors = new Uint8Array(4 * count);
  const xs = new Float32Array(BATCH);
  const ys = new Float32Array(BATCH);
  const zs = new Float32Array(BATCH);
  const values = new Float32Array(BATCH);
  const s = [0, 1, 2].map(() => new Float32Array(BATCH));
  const depth = cell / 16;
  batches(count, shouldStop, (from, to) => {
    const n = to - from;
    for (let i = 0; i < n; i++) {
      const o = 3 * (from + i);
      xs[i] = positions[o] - normals[o] * depth;
      ys[i] = positions[o + 1] - normals[o + 1] * depth;
      zs[i] = positions[o + 2] - normals[o + 2] * depth;
    }
    const view = (array) => array.subarray(0, n);
    model.evaluateBatch(view(xs), view(ys), view(zs), params, view(values), s.map(view));
    const rgb = s.map((c) => Float32Array.from(c.subarray(0, n)));
    // Where that point is not inside, the bracket's inside end (a corner, for a cap).
    const retry = [];
    for (let i = 0; i < n; i++) if (!(values[i] >= 0) || edges.capped[from + i]) retry.push(i);
    if (retry.length) {
      retry.forEach((i, r) => {
        const o = 3 * (from + i);
        const t = tIn[from + i];
        xs[r] = edges.origin[o] + t * edges.dir[o];
        ys[r] = edges.origin[o + 1] + t * edges.dir[o + 1];
        zs[r] = edges.origin[o + 2] + t * edges.dir[o + 2];
      });
      const m = retry.length;
      model.evaluateBatch(xs.subarray(0, m), ys.subarray(0, m), zs.subarray(0, m), params, values.subarray(0, m), s.map((c) => c.subarray(0, m)));
      retry.forEach((i, r) => { for (let k = 0; k < 3; k++) rgb[k][i] = s[k][r]; });
    }
    for (let i = 0; i < n; i++) {
      const o = 4 * (from + i);
      for (let k = 0; k < 3; k++) colors[o + k] = byte(rgb[k][i]);
      colors[o + 3] = 255;
    }
  });
  return colors;
}
