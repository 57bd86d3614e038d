// The cell tables of the client's marching cubes (mesher.js), derived from the cube's geometry
// when the module loads rather than typed in, and the triangulation of the loops they give:
// the scheme of the server's mesher (crates/mesh/src/mc_tables.rs), so both make one surface.
//
// Corner c of a cell sits at offset (c & 1, c >> 1 & 1, c >> 2 & 1). Edge 4a + k runs along
// axis a, and k packs the other two coordinates of its corners, lower axis first. Face 2a + s
// is the face at offset s on axis a.
//
// The surface meets each face of a cell in segments joining the face's crossing edges (edges
// whose corners differ in sign). Walking a face's corners counter-clockwise seen from outside
// the cell, a segment runs from the edge that enters the inside to the one that leaves it; the
// two cells on a face see its corners in opposite orders, so they run its segments in opposite
// directions. Each crossing edge lies on two faces, starting a segment on one and ending one on
// the other, so the segments chain into directed loops, each counter-clockwise seen from
// outside the solid. A face whose inside corners are diagonal is ambiguous: its segments cut
// off either the inside corners (separate) or the outside ones (joined). The mesher decides it
// from the face's four samples alone, so both cells on the face decide alike; LOOPS holds the
// loops of every case under every choice on its ambiguous faces.

/** The two axes other than each axis, in increasing order. */
const OTHER_AXES = [[1, 2], [0, 2], [0, 1]];

/** The two corners of each edge, lower corner first. */
export const EDGE_CORNERS = Array.from({ length: 12 }, (_, e) => {
  const [u, v] = OTHER_AXES[e >> 2];
  const base = ((e & 1) << u) | (((e >> 1) & 1) << v);
  return [base, base | (1 << (e >> 2))];
});

/** The edge joining corners a and b (which differ in one bit). */
export function edgeOf(a, b) {
  const lower = Math.min(a, b);
  const axis = 31 - Math.clz32(a ^ b);
  const [u, v] = OTHER_AXES[axis];
  return 4 * axis + ((lower >> u) & 1) + (((lower >> v) & 1) << 1);
}

/** The corners of each face, counter-clockwise seen from outside the cell. */
export const FACE_CORNERS = Array.from({ length: 6 }, (_, f) => {
  const axis = f >> 1;
  const side = f & 1;
  // u x v = axis, so (0,0), (1,0), (1,1), (0,1) in (u, v) turns counter-clockwise about +axis;
  // the low face, whose outward normal is -axis, takes the reverse order.
  const [u, v] = [(axis + 1) % 3, (axis + 2) % 3];
  const uv = side ? [[0, 0], [1, 0], [1, 1], [0, 1]] : [[0, 0], [0, 1], [1, 1], [1, 0]];
  return uv.map(([a, b]) => (side << axis) | (a << u) | (b << v));
});

/** The faces (a bit mask over face numbers) that contain each edge. */
export const EDGE_FACES = Array.from({ length: 12 }, () => 0);
FACE_CORNERS.forEach((corners, f) => {
  corners.forEach((c, i) => { EDGE_FACES[edgeOf(c, corners[(i + 1) % 4])] |= 1 << f; });
});

const inside = (cube, corner) => ((cube >> corner) & 1) === 1;

function faceIsAmbiguous(cube, face) {
  const c = FACE_CORNERS[face].map((k) => inside(cube, k));
  return c[0] === c[2] && c[1] === c[3] && c[0] !== c[1];
}

/** The ambiguous faces of each case (cube of inside-corner bits), as a mask over faces. */
export const AMBIGUOUS = Uint8Array.from({ length: 256 }, (_, cube) => {
  let mask = 0;
  for (let f = 0; f < 6; f++) if (faceIsAmbiguous(cube, f)) mask |= 1 << f;
  return mask;
});

/** The directed loops (arrays of edges) of a case with the faces of `joined` joined. */
function buildLoops(cube, joined) {
  const next = new Array(12).fill(-1); // next[e]: where the segment starting at edge e ends
  FACE_CORNERS.forEach((corners, f) => {
    const inn = corners.map((k) => inside(cube, k));
    const edge = (i) => edgeOf(corners[i % 4], corners[(i + 1) % 4]); // face edge i: corners i, i + 1
    if (faceIsAmbiguous(cube, f)) {
      const join = ((joined >> f) & 1) === 1;
      inn.forEach((cornerInside, i) => {
        // Separate: cut off inside corner i, entering on the edge before it and leaving after.
        if (!join && cornerInside) next[edge(i + 3)] = edge(i);
        // Joined: cut off outside corner i, entering on the edge after it and leaving before.
        if (join && !cornerInside) next[edge(i)] = edge(i + 3);
      });
      return;
    }
    const enter = [0, 1, 2, 3].find((i) => !inn[i] && inn[(i + 1) % 4]);
    const leave = [0, 1, 2, 3].find((i) => inn[i] && !inn[(i + 1) % 4]);
    if (enter !== undefined) next[edge(enter)] = edge(leave);
  });
  const loops = [];
  const seen = new Array(12).fill(false);
  for (let start = 0; start < 12; start++) {
    if (next[start] < 0 || seen[start]) continue;
    const loop = [];
    for (let e = start; !seen[e]; e = next[e]) {
      seen[e] = true;
      loop.push(e);
    }
    loops.push(Uint8Array.from(loop));
  }
  return loops;
}

/**
 * LOOPS[64 * cube + joined]: the loops of a case, `joined` a mask over its ambiguous faces
 * (entries with other bits are empty).
 */
export const LOOPS = Array.from({ length: 256 * 64 }, (_, i) => {
  const cube = i >> 6;
  const joined = i & 63;
  return (joined & ~AMBIGUOUS[cube]) === 0 ? buildLoops(cube, joined) : [];
});

/** The low faces (-x, -y, -z) as a mask over face numbers. */
const LOW_FACES = 0b010101;

/**
 * Whether loop vertices i < j may be joined by a triangle side. Neighbours are joined by a face
 * segment. A chord between two vertices of one face lies on that face, and the cell on its
 * other side might take the same chord, giving that edge four triangles; so such chords are
 * allowed only on the cell's high faces, which makes the lower cell the only one that may use
 * them. Chords between vertices sharing no face cross the cell's interior and are allowed.
 */
function chordAllowed(edges, i, j) {
  return j === i + 1 || (i === 0 && j === edges.length - 1) || (EDGE_FACES[edges[i]] & EDGE_FACES[edges[j]] & LOW_FACES) === 0;
}

/**
 * Triangulates one loop: `edges` its cell edges, `at(i, k)` coordinate k of its vertex i.
 * Calls `emit(a, b, c)` with loop positions, keeping the loop's orientation, using allowed
 * chords only, and taking a triangulation of least total chord length (for a quad, the shorter
 * diagonal, as both cross the cell). Returns false, emitting nothing, where no triangulation
 * uses allowed chords alone: that depends on the edges only, and happens for 12 loop variants
 * (nine-sided loops around a corner through its three ambiguous faces), which the mesher fans
 * around a centre vertex.
 */
export function triangulate(edges, at, emit) {
  const n = edges.length;
  const squared = (a, b) => (at(b, 0) - at(a, 0)) ** 2 + (at(b, 1) - at(a, 1)) ** 2 + (at(b, 2) - at(a, 2)) ** 2;
  if (n === 3) {
    emit(0, 1, 2);
    return true;
  }
  if (n === 4) {
    if (squared(0, 2) <= squared(1, 3)) { emit(0, 1, 2); emit(0, 2, 3); } else { emit(1, 2, 3); emit(1, 3, 0); }
    return true;
  }
  // cost[i * n + j]: least chord length of a triangulation of the sub-polygon i..j, whose
  // closing side (i, j) must be allowed (infinite where none is).
  const cost = new Float64Array(n * n).fill(Infinity);
  const split = new Uint8Array(n * n);
  for (let i = 0; i + 1 < n; i++) cost[i * n + i + 1] = 0;
  for (let span = 2; span < n; span++) {
    for (let i = 0; i + span < n; i++) {
      const j = i + span;
      if (!chordAllowed(edges, i, j)) continue;
      const side = span === n - 1 ? 0 : Math.sqrt(squared(i, j));
      for (let k = i + 1; k < j; k++) {
        const c = cost[i * n + k] + cost[k * n + j] + side;
        if (c < cost[i * n + j]) { cost[i * n + j] = c; split[i * n + j] = k; }
      }
    }
  }
  if (cost[n - 1] === Infinity) return false;
  const stack = [[0, n - 1]];
  while (stack.length) {
    const [i, j] = stack.pop();
    const k = split[i * n + j];
    emit(i, k, j);
    if (k > i + 1) stack.push([i, k]);
    if (j > k + 1) stack.push([k, j]);
  }
  return true;
}
