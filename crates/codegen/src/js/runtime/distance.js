//@ along_and_radial
// x − centre split into the coordinate along `axis` and the distance from that axis.
function along_and_radial(x, c, axis) {
  const d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
  const b = d[(axis + 1) % 3], e = d[(axis + 2) % 3];
  return [d[axis], Math.sqrt(b * b + e * e)];
}
//@ d_cone: along_and_radial
// Minus the distance to the double cone of slope r about the axis.
function d_cone(x, center, r, axis) {
  const [along, radial] = along_and_radial(x, center, axis);
  const t = Math.atan(r);
  return -(radial * Math.cos(t) - Math.abs(along) * Math.sin(t));
}
//@ hfDConeX: d_cone
function hfDConeX(x, center, r) {
  return d_cone(x, center, r, 0);
}
//@ hfDConeY: d_cone
function hfDConeY(x, center, r) {
  return d_cone(x, center, r, 1);
}
//@ hfDConeZ: d_cone
function hfDConeZ(x, center, r) {
  return d_cone(x, center, r, 2);
}
//@ d_torus: along_and_radial
// r0 minus the distance to the circle of radius R about the axis.
function d_torus(x, center, R, r0, axis) {
  const [along, radial] = along_and_radial(x, center, axis);
  const off = radial - R;
  return -(Math.sqrt(off * off + along * along) - r0);
}
//@ hfDTorusX: d_torus
function hfDTorusX(x, center, R, r0) {
  return d_torus(x, center, R, r0, 0);
}
//@ hfDTorusY: d_torus
function hfDTorusY(x, center, R, r0) {
  return d_torus(x, center, R, r0, 1);
}
//@ hfDTorusZ: d_torus
function hfDTorusZ(x, center, R, r0) {
  return d_torus(x, center, R, r0, 2);
}
//@ hfDCylinder
// R minus the distance to the line through `center` along `u`.
function hfDCylinder(x0, x1, u, R) {
  const x2 = [x1[0] + u[0], x1[1] + u[1], x1[2] + u[2]];
  const x21 = [x2[0] - x1[0], x2[1] - x1[1], x2[2] - x1[2]];
  const x10 = [x1[0] - x0[0], x1[1] - x0[1], x1[2] - x0[2]];
  const cp = [
    x21[1] * x10[2] - x10[1] * x21[2],
    x21[2] * x10[0] - x21[0] * x10[2],
    x21[0] * x10[1] - x21[1] * x10[0],
  ];
  const d1 = cp[0] * cp[0] + cp[1] * cp[1] + cp[2] * cp[2];
  const d2 = x21[0] * x21[0] + x21[1] * x21[1] + x21[2] * x21[2];
  if (d2 === 0) return null;
  return R - Math.sqrt(d1 / d2);
}
//@ hfDEllipsoid
// The distance to the ellipsoid surface, positive inside, by at most 128 Newton steps on the
// multiplied-out Σ a²(x − x0)²/(t + a²)² = 1; the sentinel for a half-axis below 1e-6.
function hfDEllipsoid(x, centre, a, b, c) {
  if (Math.abs(a) < 1e-6 || Math.abs(b) < 1e-6 || Math.abs(c) < 1e-6) return -1111111111111;
  const xx = x[0] - centre[0], yy = x[1] - centre[1], zz = x[2] - centre[2];
  const a2 = a * a, b2 = b * b, c2 = c * c;
  const a2u2 = a2 * (xx * xx), b2v2 = b2 * (yy * yy), c2w2 = c2 * (zz * zz);
  const ur = xx / a, vr = yy / b, wr = zz / c;
  const length = Math.sqrt(xx * xx + yy * yy + zz * zz);
  const inside = ur * ur + vr * vr + wr * wr < 1;
  let t = 0;
  if (!inside) {
    let max = a;
    if (b > max) max = b;
    if (c > max) max = c;
    t = max * length;
  }
  for (let i = 0; i < 128; i++) {
    const p = t + a2, q = t + b2, r = t + c2;
    const p2 = p * p, q2 = q * q, r2 = r * r;
    const s = p2 * q2 * r2 - a2u2 * q2 * r2 - b2v2 * p2 * r2 - c2w2 * p2 * q2;
    if (Math.abs(s) < 1e-6) break;
    const pq = p * q, pr = p * r, qr = q * r;
    const pqr = p * q * r;
    const ds = 2 * (pqr * (qr + pr + pq) - a2u2 * qr * (q + r) - b2v2 * pr * (p + r) - c2w2 * pq * (p + q));
    t -= s / ds;
  }
  const cx = (a2 * x[0] + t * centre[0]) / (t + a2);
  const cy = (b2 * x[1] + t * centre[1]) / (t + b2);
  const cz = (c2 * x[2] + t * centre[2]) / (t + c2);
  const dx = cx - x[0], dy = cy - x[1], dz = cz - x[2];
  const distance = Math.sqrt(dx * dx + dy * dy + dz * dz);
  return inside ? distance : -distance;
}
//@ quartic
// The real roots of polynomials up to degree 4 (Fayolle's quartic.c), as arrays in the
// order the solver finds them.
function q_signum(x) {
  return x === 0 ? 0 : x < 0 ? -1 : 1;
}
// a / b, with 0/0 = 0 and "overflow" giving ±1e10.
function q_fdiv(a, b) {
  if (b === 0) return a === 0 ? 0 : 1e10 * q_signum(a);
  if (a === 0) return 0;
  if (a + b === a) return 1e10 * q_signum(a) * q_signum(b);
  return a / b;
}
function q_quadratic(c2, c1, c0) {
  if (c2 === 0) return c1 === 0 ? [] : [q_fdiv(-c0, c1)];
  const d = c1 * c1 - 4 * c2 * c0;
  if (d === 0) return [q_fdiv(-c1, 2 * c2)];
  if (d > 0) return [q_fdiv(-c1 + Math.sqrt(d), 2 * c2), q_fdiv(-c1 - Math.sqrt(d), 2 * c2)];
  return [];
}
function q_cubic(c3, c2, c1, c0) {
  if (c3 === 0) return q_quadratic(c2, c1, c0);
  if (c2 === 0 && c1 === 0) return [Math.cbrt(q_fdiv(-c0, c3))];
  if (c0 === 0) return [0, ...q_quadratic(c3, c2, c1).filter((r) => r !== 0)];
  let k, p, q;
  if (c2 !== 0) {
    k = q_fdiv(-c2, 3 * c3);
    p = q_fdiv(3 * c3 * c1 - c2 * c2, -3 * c3 * c3);
    q = q_fdiv(2 * c2 * c2 * c2 - 9 * c3 * c2 * c1 + 27 * c3 * c3 * c0, -27 * c3 * c3 * c3);
  } else {
    k = 0;
    p = q_fdiv(-c1, c3);
    q = q_fdiv(-c0, c3);
  }
  const pD3E3 = p * p / 27 * p;
  const w = q / 4 * q - pD3E3;
  if (w < 0) {
    // Three real roots, by the trigonometric method.
    const a = Math.acos(q_fdiv(q, 2 * Math.sqrt(pD3E3))) / 3;
    const t = Math.sqrt(p * 1.33333333333333);
    const rad120 = 2 * Math.PI / 3, rad240 = 4 * Math.PI / 3;
    return [t * Math.cos(a) + k, t * Math.cos(a + rad120) + k, t * Math.cos(a + rad240) + k];
  }
  if (w === 0) return [2 * Math.cbrt(q / 2) + k];
  return [Math.cbrt(q / 2 + Math.sqrt(w)) + Math.cbrt(q / 2 - Math.sqrt(w)) + k];
}
// Ferrari's method: two quadratic factors from the largest root of the resolvent cubic.
function q_quartic(c4, c3, c2, c1, c0) {
  if (c0 === 0) return [0, ...q_cubic(c4, c3, c2, c1).filter((r) => r !== 0)];
  const a3 = q_fdiv(c3, c4), a2 = q_fdiv(c2, c4), a1 = q_fdiv(c1, c4), a0 = q_fdiv(c0, c4);
  const v = q_cubic(-8, 4 * a2, 8 * a0 - 2 * a1 * a3, a1 * a1 - a0 * (4 * a2 - a3 * a3));
  // The C code reads the first root even where the cubic found none (its array starts 0).
  let hi = v.length > 0 ? v[0] : 0;
  if (v.length === 2) {
    if (v[1] > hi) hi = v[1];
  } else if (v.length === 3) {
    const larger = v[1] > v[2] ? v[1] : v[2];
    if (larger > hi) hi = larger;
  }
  if (!(hi * hi > a0)) return [];
  const b = Math.sqrt(hi * hi - a0);
  const m = q_fdiv(a3 * hi - a1, 2 * b);
  return [...q_quadratic(1, a3 / 2 + m, hi + b), ...q_quadratic(1, a3 / 2 - m, hi - b)];
}
//@ blend_union
// max(f1, f2) rounded by circles of radius r within |f1 − f2| ≤ r.
function blend_union(xt, yt, r) {
  if (yt <= xt + r && yt >= xt - r) {
    const aa = 2;
    const b = -2 * xt - 4 * r - 2 * yt;
    const c = xt * xt + yt * yt + r * r + 2 * xt * r + 2 * yt * r;
    const ds = b * b - 4 * aa * c;
    if (ds >= 0) return (-b - Math.sqrt(ds)) / (2 * aa);
  } else {
    if (yt < xt - r) return xt;
    if (yt > xt + r) return yt;
  }
  return 0;
}
//@ blend_intersection
// min(f1, f2) rounded by circles of radius r within |f1 − f2| ≤ r.
function blend_intersection(xt, yt, r) {
  if (yt <= xt + r && yt >= xt - r) {
    const aa = 2;
    const b = -2 * xt + 4 * r - 2 * yt;
    const c = xt * xt + yt * yt + r * r - 2 * xt * r - 2 * yt * r;
    const ds = b * b - 4 * aa * c;
    if (ds >= 0) return (-b + Math.sqrt(ds)) / (2 * aa);
  } else {
    if (yt < xt - r) return yt;
    if (yt > xt + r) return xt;
  }
  return 0;
}
//@ hfDBlendUni: blend_union
function hfDBlendUni(f1, f2, r) {
  return blend_union(f1, f2, r);
}
//@ hfDBlendInt: blend_intersection
function hfDBlendInt(f1, f2, r) {
  return blend_intersection(f1, f2, r);
}
//@ sardf_union: quartic blend_union
// The SARDF union: unbounded with angle alpha where both are positive, bounded by radius r
// where both are negative; values below 1e-7 in magnitude count as 0. null for a fault.
function sardf_union(xt, yt, r, alpha) {
  const ZERO = 1e-7;
  if (Math.abs(xt) < ZERO && Math.abs(yt) < ZERO) return 0;
  if (Math.abs(xt) < ZERO) {
    if (yt > 0) return yt;
    if (yt < 0) return 0;
  }
  if (Math.abs(yt) < ZERO) {
    if (xt > 0) return xt;
    if (xt < 0) return 0;
  }
  if (!(Math.abs(yt) > ZERO && Math.abs(xt) > ZERO)) return 0;
  if (yt > 0 && xt < 0) return yt;
  if (xt > 0 && yt < 0) return xt;
  if (xt > 0 && yt > 0) {
    const g = 1 / Math.tan(alpha), g2 = Math.tan(alpha), gt = xt / yt;
    if (gt < g && gt > g2) {
      const t = Math.tan(alpha);
      const aa = t * t + 2 * t - 1;
      if (aa === 0) return null;
      const b = -2 * t * (xt + yt);
      const c = xt * xt + yt * yt;
      return (-b - Math.sqrt(b * b - 4 * aa * c)) / (2 * aa);
    } else if (gt >= g) {
      return xt;
    } else if (gt <= g2) {
      return yt;
    }
  }
  if (xt < 0 && yt < 0) {
    const lim2 = (xt + 2 * r) * (xt + 2 * r) + (yt + 2 * r) * (yt + 2 * r);
    if (xt >= -r || yt >= -r || (xt >= -2 * r && yt >= -2 * r && lim2 >= r * r)) {
      const xx = -(xt * xt) / (4 * r);
      const yy = -(yt * yt) / (4 * r);
      if (xt <= yy && yt <= xx) {
        const sr = Math.sqrt(r);
        const roots = q_quartic(1, -4 * sr, -4 * r, -4 * sr * (xt + yt), -(xt * xt + yt * yt));
        if (roots.length < 2) return null;
        return -(roots[1] * roots[1]);
      }
      if (yt > xx) return yt;
      if (yy < xt) return xt;
    } else {
      return blend_union(xt, yt, r);
    }
  }
  return 0;
}
//@ sardf_intersection: quartic blend_intersection
// The SARDF intersection: bounded by radius r where both are positive, unbounded with angle
// alpha where both are negative. null for a fault.
function sardf_intersection(xt, yt, r, alpha) {
  const ZERO = 1e-7;
  if (Math.abs(xt) < ZERO && Math.abs(yt) < ZERO) return 0;
  if (Math.abs(yt) < ZERO) {
    if (xt > 0) return 0;
    if (xt < 0) return xt;
  }
  if (Math.abs(xt) < ZERO) {
    if (yt > 0) return 0;
    if (yt < 0) return yt;
  }
  if (!(Math.abs(yt) > ZERO && Math.abs(xt) > ZERO)) return 0;
  if (xt < 0 && yt > 0) return xt;
  if (yt < 0 && xt > 0) return yt;
  if (xt > 0 && yt > 0) {
    const lim = (xt - 2 * r) * (xt - 2 * r) + (yt - 2 * r) * (yt - 2 * r);
    if (xt <= r || yt <= r || (xt <= 2 * r && yt <= 2 * r && lim >= r * r)) {
      const xx = xt * xt / (4 * r);
      const yy = yt * yt / (4 * r);
      if (xx <= yt && yy <= xt) {
        const sr = Math.sqrt(r);
        const roots = q_quartic(1, -4 * sr, -4 * r, 4 * (xt + yt) * sr, -(xt * xt + yt * yt));
        if (roots.length < 2) return null;
        return roots[1] * roots[1];
      }
      if (xx > yt) return yt;
      if (yy > xt) return xt;
    } else {
      return blend_intersection(xt, yt, r);
    }
  }
  if (xt < 0 && yt < 0) {
    const g = 1 / Math.tan(alpha), g2 = Math.tan(alpha), gt = xt / yt;
    if (gt < g && gt > g2) {
      const t = Math.tan(alpha);
      const aa = 1 - t * t - 2 * t;
      if (aa === 0) return null;
      const b = 2 * t * (xt + yt);
      const c = -xt * xt - yt * yt;
      return (-b - Math.sqrt(b * b - 4 * aa * c)) / (2 * aa);
    } else if (gt >= g) {
      return xt;
    } else if (gt <= g2) {
      return yt;
    }
  }
  return 0;
}
//@ hfDUni: sardf_union
function hfDUni(f1, f2, r, alpha) {
  return sardf_union(f1, f2, r, alpha);
}
//@ hfDInt: sardf_intersection
function hfDInt(f1, f2, r, alpha) {
  return sardf_intersection(f1, f2, r, alpha);
}
//@ hfDSub: sardf_intersection
function hfDSub(f1, f2, r, alpha) {
  return sardf_intersection(f1, -f2, r, alpha);
}
//@ hfSawtooth
// The first n − 1 terms of the Fourier series of a sawtooth, (2/(aπ))·(1/2 − Σ sin(2πk·freq·t)/k);
// 0 if n (truncated) is at most 1.
function hfSawtooth(t, n, a, freq) {
  n = Math.trunc(n);
  if (n !== n || n <= 1) return 0;
  if (n > 100000 || a === 0) return null;
  let res = 0.5;
  for (let k = 1; k < n; k++) res -= Math.sin(2 * Math.PI * k * freq * t) / k;
  return res * (2 / (a * Math.PI));
}
