//@ hfBezierVolume: hf_pow
// A trivariate Bernstein polynomial over a box, clipped to the box by R-intersection: l, m
// and n control points along x, z and y (as the original pairs them), control point
// (i, j, k) at w[i·m·n + j·n + k]. null for a fault.
function hfBezierVolume(x, l, m, n, bbox, w) {
  // The number of control points along an axis: C's (int), at most 21.
  const points = (v) => {
    const k = Math.trunc(v);
    return k !== k || k > 21 ? null : Math.max(k, 0);
  };
  l = points(l);
  m = points(m);
  n = points(n);
  if (l === null || m === null || n === null || l * m * n > w.length) return null;
  const t = [0, 0, 0];
  for (let axis = 0; axis < 3; axis++) {
    const width = bbox[axis + 3] - bbox[axis];
    if (width === 0) return null;
    t[axis] = (x[axis] - bbox[axis]) / width;
  }
  // C(n, i), exact for n ≤ 20, and the Bernstein polynomials with C's pow.
  const binomial = (n, i) => {
    let c = 1;
    for (let k = 0; k < i; k++) c = c * (n - k) / (k + 1);
    return c;
  };
  const bernstein = (count, t) => {
    const b = [];
    for (let i = 0; i < count; i++) b.push(binomial(count - 1, i) * hf_pow(1 - t, count - 1 - i) * hf_pow(t, i));
    return b;
  };
  const bu = bernstein(l, t[0]), bv = bernstein(m, t[2]), bw = bernstein(n, t[1]);
  let value = 0;
  for (let i = 0; i < l; i++) {
    for (let j = 0; j < m; j++) {
      for (let k = 0; k < n; k++) value += bu[i] * bv[j] * bw[k] * w[i * m * n + j * n + k];
    }
  }
  const inside = (axis) => (bbox[axis + 3] - x[axis]) * (x[axis] - bbox[axis]);
  const rInt = (f1, f2) => f1 + f2 - Math.sqrt(f1 * f1 + f2 * f2);
  return rInt(rInt(rInt(inside(0), inside(1)), inside(2)), value);
}
