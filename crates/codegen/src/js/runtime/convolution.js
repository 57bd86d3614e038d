//@ vec3
// Small vector helpers on [x, y, z] arrays.
function v3(a, i) {
  return [a[i], a[i + 1], a[i + 2]];
}
function v3_sub(a, b) {
  return [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
}
function v3_dot(a, b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
function v3_norm(a) {
  return Math.sqrt(v3_dot(a, a));
}
//@ hfConvPoint: vec3
// The Cauchy kernel 1/(1+S²r²)² summed over points.
function hfConvPoint(x, vect, s, t) {
  const p = v3(x, 0);
  let f = 0;
  for (let n = 0; n < s.length; n++) {
    const d = v3_sub(v3(vect, 3 * n), p);
    const k = 1 + s[n] * s[n] * v3_dot(d, d);
    f += 1 / (k * k);
  }
  return f - t;
}
//@ segment: vec3
// A point seen from a segment: [length, coordinate along it from its start, squared
// distance from the start], or null for a zero-length segment.
function segment(begin, end, x) {
  const l = v3_norm(v3_sub(end, begin));
  if (l === 0) return null;
  const e = v3_sub(end, begin);
  const a = [e[0] / l, e[1] / l, e[2] / l];
  const d = v3_sub(x, begin);
  return [l, v3_dot(d, a), v3_dot(d, d)];
}
// 1 + S²·(squared distance from the end).
function segment_q2([l, xx, d2], s) {
  return 1 + s * s * (d2 + l * l - 2 * l * xx);
}
// The integral of the kernel along the segment, given q2.
function segment_integral([l, xx, d2], s, q2) {
  const p = Math.sqrt(1 + s * s * (d2 - xx * xx));
  return xx / (2 * p * p * (p * p + s * s * xx * xx))
    + (l - xx) / (2 * p * p * q2)
    + (Math.atan(s * xx / p) + Math.atan(s * (l - xx) / p)) / (2 * s * p * p * p);
}
//@ sum_segments: segment
// The segment integrals of hfConvLine and hfConvCurve (the square of the square root of q2,
// as the original); null where a segment has zero length or S is 0.
function sum_segments(x, s, ends) {
  let f = 0;
  for (let n = 0; n < s.length; n++) {
    const [begin, end] = ends(n);
    const seg = segment(begin, end, x);
    if (seg === null || s[n] === 0) return null;
    const q = Math.sqrt(segment_q2(seg, s[n]));
    f += segment_integral(seg, s[n], q * q);
  }
  return f;
}
//@ hfConvLine: sum_segments vec3
function hfConvLine(x, begin, end, s, t) {
  const f = sum_segments(v3(x, 0), s, (n) => [v3(begin, 3 * n), v3(end, 3 * n)]);
  return f === null ? null : f - t;
}
//@ hfConvCurve: sum_segments vec3
function hfConvCurve(x, vect, s, t) {
  const f = sum_segments(v3(x, 0), s, (n) => [v3(vect, 3 * n), v3(vect, 3 * n + 3)]);
  return f === null ? null : f - t;
}
//@ hfConvLineR: segment vec3
// S is 1 (or 1/R when R < 1), the sum is clamped at 1, and the threshold is the integral of
// the last segment seen from distance R off its start.
function hfConvLineR(x, begin, end, r) {
  if (r === 0) return null;
  const p = v3(x, 0);
  const s = r < 1 ? 1 / r : 1;
  let f = 0, t = 0;
  for (let n = 0; n < Math.floor(end.length / 3); n++) {
    const b = v3(begin, 3 * n), e = v3(end, 3 * n);
    const l = v3_norm(v3_sub(e, b));
    const pt = Math.sqrt(1 + s * s * (r * r));
    const qt2 = 1 + s * s * (r * r + l * l);
    t = l / (2 * (pt * pt) * qt2) + Math.atan(s * l / pt) / (2 * s * (pt * pt) * pt);
    // Once the sum reaches 1 the original ignores the remaining segments.
    if (f < 1) {
      const seg = segment(b, e, p);
      if (seg === null) return null;
      f += segment_integral(seg, s, segment_q2(seg, s));
      if (f > 1) f = 1;
    }
  }
  return f - t;
}
//@ rotation: vec3
// The rotation by the angle with cosine c and sine s about the unit axis u, as rows.
function rotation([i, j, k], c, s) {
  const oc = 1 - c;
  return [
    [c + i * i * oc, -(k * s) + i * j * oc, j * s + k * i * oc],
    [k * s + i * j * oc, c + j * j * oc, -(i * s) + j * k * oc],
    [-(j * s) + k * i * oc, i * s + j * k * oc, c + k * k * oc],
  ];
}
function rotate(m, v) {
  return [v3_dot(m[0], v), v3_dot(m[1], v), v3_dot(m[2], v)];
}
//@ arc_integral
// The original's atanh, log((1+z)·sqrt(1/(1−z²))).
function arc_atanh(z) {
  return Math.log((1 + z) * Math.sqrt(1 / (1 - z * z)));
}
// The integral of the kernel over the angle t in [0, th] along the circle of radius r about
// the origin in the z = 0 plane, at p.
function arc_integral([x, y, z], r, s, th) {
  const s2 = s * s, r2 = r * r;
  const a = 2 * r * s * s;
  const d2 = x * x + y * y + z * z;
  const b = 1 + r2 * s2 + s2 * d2;
  const w = 1 + s2 * d2;
  const p2 = -((r2 * r2) * (s2 * s2)) + 2 * r2 * s2 * (s2 * (d2 - 2 * (z * z)) - 1) - w * w;
  const p1 = Math.sqrt(Math.abs(p2));
  const p3 = p1 * p2;
  const sin = Math.sin(th), cos = Math.cos(th), tan = Math.tan(th / 2);
  const f1 = (b * y) / (x * p2 * (a * x - b))
    + (a * (x * x + y * y) * sin - b * y) / (x * p2 * (a * (x * cos + y * sin) - b));
  const f2 = p2 < 0
    ? 2 * b * (Math.atan(-a * y / p1) + Math.atan((a * y - (a * x + b) * tan) / p1)) / p3
    : 2 * b * (arc_atanh(a * y / p1) + arc_atanh(((a * x + b) * tan - a * y) / p1)) / p3;
  return f1 + f2;
}
//@ hfConvArc: vec3 rotation arc_integral
// Arc n: centre, radius, angle theta[n] (degrees) in the plane rotated by angle[n] degrees
// about axis n. Every call adds 1e-6 to angle[n] and clamps theta[n], as the original.
function hfConvArc(x, center, radius, theta, axis, angle, s, t) {
  const rd = 3.141592 / 180;
  const p = v3(x, 0);
  let f = 0;
  for (let n = 0; n < s.length; n++) {
    const c = v3(center, 3 * n);
    const r = radius[n];
    const ax = v3(axis, 3 * n);
    angle[n] += 1e-6;
    const turn = angle[n];
    const u = [ax[0] + 1e-6, ax[1] + 1e-6, ax[2] + 1e-6];
    let length = v3_norm(u);
    if (length < 1e-6) length = 1e-6;
    const m = rotation([u[0] / length, u[1] / length, u[2] / length], Math.cos(rd * -turn), Math.sin(rd * -turn));
    const local = rotate(m, v3_sub(p, c));
    if (theta[n] > 360) theta[n] = 360;
    if (theta[n] > 180) {
      const overTh = (theta[n] - 180) * rd;
      theta[n] = 180;
      const halfTurn = rotation([0, 0, 1], Math.cos(rd * -180), Math.sin(rd * -180));
      f += arc_integral(rotate(halfTurn, local), r, s[n], overTh);
    }
    f += arc_integral(local, r, s[n], theta[n] * rd);
  }
  return f - t;
}
//@ triangle_integral: vec3
// S³ times the integral of the kernel over the triangle (a1, a2, a3) at x, or null where
// the triangle is degenerate or S is 0.
function triangle_integral(a1, a2, a3, s, x) {
  const l0 = v3_norm(v3_sub(a2, a1)), l1 = v3_norm(v3_sub(a3, a2)), l2 = v3_norm(v3_sub(a1, a3));
  // Make a1-a2 the longest side, so that the foot b of the height from a3 lies on it.
  if (l1 >= l2 && l1 > l0) {
    [a1, a2, a3] = [a2, a3, a1];
  } else if (l2 >= l1 && l2 > l0) {
    [a1, a2, a3] = [a3, a1, a2];
  }
  const len0 = v3_norm(v3_sub(a2, a1));
  const a21 = v3_sub(a2, a1), a13 = v3_sub(a1, a3);
  const len0Sq = len0 * len0;
  if (len0Sq === 0 || s === 0) return null;
  const t = -v3_dot(a21, a13) / len0Sq;
  const b = [a1[0] + t * a21[0], a1[1] + t * a21[1], a1[2] + t * a21[2]];
  const d = v3_sub(x, b);
  let ue = v3_sub(a2, b), ve = v3_sub(a3, b);
  const ul = v3_norm(ue), vl = v3_norm(ve);
  if (ul === 0 || vl === 0) return null;
  ue = [ue[0] / ul, ue[1] / ul, ue[2] / ul];
  ve = [ve[0] / vl, ve[1] / vl, ve[2] / vl];
  const d2 = v3_dot(d, d);
  const u = v3_dot(d, ue), v = v3_dot(d, ve);
  const h = vl;
  const e1 = v3_norm(v3_sub(a1, b));
  const e2 = ul;
  const g = v - h;
  const m = e2 * g + u * h;
  const k = u * h - e1 * g;
  const c2 = 1 / (s * s) + d2 - u * u;
  const c = Math.sqrt(c2);
  const q = c2 - v * v;
  const w = c2 - 2 * v * h + h * h;
  const a = Math.sqrt(e1 * e1 * w + h * h * (q + u * u) - 2 * e1 * h * u * g);
  const bb = Math.sqrt(e2 * e2 * w + h * h * (q + u * u) + 2 * e2 * h * u * g);
  const n1 = e1 + u;
  const n2 = e2 - u;
  const n3 = e1 * n1 + v * h;
  const n4 = -e1 * u - g * h;
  const n5 = -e2 * n2 - v * h;
  const n6 = -e2 * u + g * h;
  const arc1 = k * (Math.atan(n3 / a) + Math.atan(n4 / a)) / a;
  const arc2 = m * (Math.atan(n5 / bb) + Math.atan(n6 / bb)) / bb;
  const arc3 = v * (Math.atan(n1 / c) + Math.atan(n2 / c)) / c;
  return (arc1 + arc2 + arc3) / (2 * q * s);
}
//@ hfConvTriangle: triangle_integral vec3
function hfConvTriangle(x, vect, s, t) {
  const p = v3(x, 0);
  let f = 0;
  for (let n = 0; n < s.length; n++) {
    const i = triangle_integral(v3(vect, 9 * n), v3(vect, 9 * n + 3), v3(vect, 9 * n + 6), s[n], p);
    if (i === null) return null;
    f += i;
  }
  return f - t;
}
//@ hfConvMesh: triangle_integral vec3
// Triangle n has the 1-based vertex numbers tri[3n+1..3n+3] (truncated).
function hfConvMesh(x, vect, tri, s, t) {
  const p = v3(x, 0);
  const vertices = Math.floor(vect.length / 3);
  const vertex = (i) => {
    const number = Math.trunc(tri[i]);
    return number >= 1 && number <= vertices ? v3(vect, 3 * (number - 1)) : null;
  };
  let f = 0;
  for (let n = 0; n < s.length; n++) {
    const a1 = vertex(3 * n), a2 = vertex(3 * n + 1), a3 = vertex(3 * n + 2);
    if (a1 === null || a2 === null || a3 === null) return null;
    const i = triangle_integral(a1, a2, a3, s[n], p);
    if (i === null) return null;
    f += i;
  }
  return f - t;
}
