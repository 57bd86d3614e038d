//@ hf_round
// HF_round: half up.
float hf_round(float v) {
  float c = ceil(v);
  return c - v > 0.5 ? c - 1.0 : c;
}
//@ hf_pow
// IEEE pow, which GLSL leaves undefined for a negative base.
float hf_pow(float a, float b) {
  if (a == 1.0 || b == 0.0) return 1.0;
  if (a > 0.0) return pow(a, b);
  if (a == 0.0) return b > 0.0 ? 0.0 : uintBitsToFloat(0x7f800000u);
  if (b != floor(b)) return uintBitsToFloat(0x7fc00000u);
  float m = pow(-a, b);
  return mod(b, 2.0) == 0.0 ? m : -m;
}
//@ gardner
// Gardner's solid noise, scaled from ±(2.17/1.17)³ onto 0..1.
float gardner(float x, float y, float z, float phase, float freq) {
  float ax = freq * x, ay = freq * y, az = freq * z;
  float sx = sin(ax), sy = sin(ay), sz = sin(az);
  float second = 1.0 / 1.17;
  float product = (sx + second * sin(ax / 1.35 + phase * sz)) * (sy + second * sin(ay / 1.35 + phase * sx))
    * (sz + second * sin(az / 1.35 + phase * sy));
  float r = 2.17 / 1.17;
  float low = -(r * r * r);
  return (product - low) / (-low - low);
}
//@ hfA_NoiseG: gardner
float $NAME(float x[$0], float freq, float phase) {
  return gardner(x[0], x[1], x[2], phase, freq);
}
//@ hfA_Circles
// The fractional part of the distance from the origin, in bands (the first one wins).
float $NAME(float x[$0], inout float outc[$1], inout float colours[$2], float thresholds[$3]) {
  int marker = $3;
  if (marker < $2) colours[marker] = 1.1;
  float v = mod(sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), 1.0);
  for (int i = 0; i + 1 < $3; i++) {
    if (v >= thresholds[i] && v < thresholds[i + 1]) {
      for (int j = 0; j < $1; j++) outc[j] = colours[$1 * i + j];
      break;
    }
  }
  return 1.0;
}
//@ hfA_Crackles: gardner
// Three Gardner noises of mixed coordinates, cycled, in bands (the last one wins).
float $NAME(float x[$0], inout float outc[$1], float freq, inout float colours[$3], float thresholds[$4]) {
  int marker = $4;
  if (marker < $3) colours[marker] = 1.1;
  float phase = (abs(x[0]) + abs(x[1]) + abs(x[2])) / 3.0;
  float v = -1.0 + gardner(x[0], x[0], x[2], phase, freq) * 2.0
    + (-1.0 + gardner(x[1], x[1], x[0], phase, freq) * 2.0)
    + (-1.0 + gardner(x[2], x[2], x[1], phase, freq) * 2.0);
  float k = trunc((v - floor(v)) * 1000.0);
  v = (1.0 + sin(k * 2.0 * 3.14159265358979 / 1000.0)) / 2.0;
  for (int i = 0; i + 1 < $4; i++) {
    if (v >= thresholds[i] && v < thresholds[i + 1]) {
      for (int j = 0; j < $1; j++) outc[j] = colours[$1 * i + j];
    }
  }
  return 1.0;
}
//@ hfA_CheckerBoard
float $NAME(float x[$0], float block[$1], float gap[$2], inout float outc[$3], float cBlock[$4], float cGap[$5]) {
  bool inside = true;
  for (int axis = 0; axis < 3; axis++) {
    float period = gap[axis] + block[axis];
    float low = period * floor(x[axis] / period);
    inside = inside && x[axis] > low && x[axis] < low + block[axis];
  }
  if ($4 == $5) {
    for (int j = 0; j < $4 && j < $5 && j < $3; j++) outc[j] = inside ? cBlock[j] : cGap[j];
  }
  return 1.0;
}
//@ noise3
// Perlin's noise3 with the reference's tables. The cell is floor(v) & 255, which is the
// reference's trunc(v + 4096) & 255 for v > -4096, without rounding v + 4096 in f32.
$PERLIN_TABLES
// The cell's index and the offset from its lower corner.
vec2 perlin_cell(float v) {
  float whole = floor(v);
  return vec2(mod(whole, 256.0), v - whole);
}
float perlin_at(int corner, float rx, float ry, float rz) {
  vec3 q = PERLIN_GRAD[corner];
  return rx * q.x + ry * q.y + rz * q.z;
}
float noise3(float x, float y, float z) {
  vec2 cx = perlin_cell(x), cy = perlin_cell(y), cz = perlin_cell(z);
  int bx0 = int(cx.x), by0 = int(cy.x), bz0 = int(cz.x);
  int bx1 = (bx0 + 1) % 256, by1 = (by0 + 1) % 256, bz1 = (bz0 + 1) % 256;
  float rx0 = cx.y, ry0 = cy.y, rz0 = cz.y;
  float rx1 = rx0 - 1.0, ry1 = ry0 - 1.0, rz1 = rz0 - 1.0;
  int i = PERLIN_PERM[bx0], j = PERLIN_PERM[bx1];
  int b00 = PERLIN_PERM[i + by0], b10 = PERLIN_PERM[j + by0], b01 = PERLIN_PERM[i + by1], b11 = PERLIN_PERM[j + by1];
  float sx = rx0 * rx0 * (3.0 - 2.0 * rx0), sy = ry0 * ry0 * (3.0 - 2.0 * ry0), sz = rz0 * rz0 * (3.0 - 2.0 * rz0);
  float a = mix(perlin_at(b00 + bz0, rx0, ry0, rz0), perlin_at(b10 + bz0, rx1, ry0, rz0), sx);
  float b = mix(perlin_at(b01 + bz0, rx0, ry1, rz0), perlin_at(b11 + bz0, rx1, ry1, rz0), sx);
  float near = mix(a, b, sy);
  a = mix(perlin_at(b00 + bz1, rx0, ry0, rz1), perlin_at(b10 + bz1, rx1, ry0, rz1), sx);
  b = mix(perlin_at(b01 + bz1, rx0, ry1, rz1), perlin_at(b11 + bz1, rx1, ry1, rz1), sx);
  return mix(near, mix(a, b, sy), sz);
}
//@ hfA_NoiseP: noise3
float $NAME(float x[$0]) {
  return noise3(x[0], x[1], x[2]);
}
//@ hfA_Turbulence: noise3
// Σ |2·noise3(x·f) - 1| / f over f = freq, freq/2, ... while f >= 1 (at most 128 in f32).
float $NAME(float x[$0], float freq) {
  float t = 0.0;
  for (int octave = 0; octave < 130 && freq >= 1.0; octave++) {
    t += abs(2.0 * noise3(x[0] * freq, x[1] * freq, x[2] * freq) - 1.0) / freq;
    freq /= 2.0;
  }
  return t;
}
//@ hfA_Spline
// A Catmull-Rom spline through knots of $0 items each.
float $NAME(inout float s[$0], float knots[$1], float v, float vmin, float vmax) {
  float x = (v - vmin) / (vmax - vmin);
  int count = $1 / $0;
  if (x < 0.0) {
    for (int i = 0; i < $0; i++) s[i] = knots[i];
  } else if (x > 1.0) {
    for (int i = 0; i < $0; i++) s[i] = knots[(count - 1) * $0 + i];
  } else {
    int spans = count - 3;
    x *= float(spans);
    int span = int(x);
    if (span >= spans) span = spans - 3;
    span = max(span, 0);
    x -= float(span);
    int first = span * $0;
    for (int i = 0; i < $0; i++) {
      float k0 = knots[first + i], k1 = knots[first + $0 + i], k2 = knots[first + 2 * $0 + i], k3 = knots[first + 3 * $0 + i];
      float c0 = -0.5 * k0 + 1.5 * k1 - 1.5 * k2 + 0.5 * k3;
      float c1 = k0 - 2.5 * k1 + 2.0 * k2 - 0.5 * k3;
      float c2 = -0.5 * k0 + 0.5 * k2;
      s[i] = ((c0 * x + c1) * x + c2) * x + k1;
    }
  }
  return 1.0;
}
//@ hfA_LookUpTable
float $NAME(float t, inout float outc[$1], float colormap[$2], float entries[$3]) {
  int chosen = $3 - 1;
  if (!(t < entries[0])) {
    for (int i = 0; i + 1 < $3; i++) {
      if (t >= entries[i] && t < entries[i + 1]) {
        chosen = i;
        break;
      }
    }
  }
  for (int j = 0; j < $1; j++) outc[j] = colormap[$1 * chosen + j];
  return 1.0;
}
//@ hfA_SmoothLookUpTable
float $NAME(float t, inout float outc[$1], float colormap[$2], float entries[$3]) {
  int chosen = $3 - 1;
  float l = 0.0;
  if (!(t < entries[0])) {
    for (int i = 0; i + 1 < $3; i++) {
      if (t >= entries[i] && t < entries[i + 1]) {
        chosen = i;
        l = (t - entries[i]) / (entries[i + 1] - entries[i]);
        break;
      }
    }
  }
  int next = min(chosen + 1, $3 - 1);
  for (int j = 0; j < $1; j++) outc[j] = (1.0 - l) * colormap[$1 * chosen + j] + l * colormap[$1 * next + j];
  return 1.0;
}
//@ hfA_RGBToHSV
float $NAME(float rgb[$0], inout float hsv[$1]) {
  float r = rgb[0], g = rgb[1], b = rgb[2];
  float lo = min(r, min(g, b)), hi = max(r, max(g, b));
  float delta = hi - lo;
  float h = 0.0;
  if (delta > 0.0) {
    if (hi == r && hi != g) h += (g - b) / delta;
    if (hi == g && hi != b) h += 2.0 + (b - r) / delta;
    if (hi == b && hi != r) h += 4.0 + (r - g) / delta;
    h *= 60.0;
  }
  hsv[0] = h;
  hsv[1] = hi > 0.0 ? delta / hi : 0.0;
  hsv[2] = hi;
  return 1.0;
}
//@ hfA_HSVToRGB
// The hue wraps into 0..360 as the reference's repeated ±360 does.
float $NAME(float hsv[$0], inout float rgb[$1]) {
  float h = hsv[0] - 360.0 * floor(hsv[0] / 360.0);
  if (h == 0.0 && hsv[0] > 0.0) h = 360.0;
  float s = hsv[1], v = hsv[2];
  vec3 c = h < 120.0 ? vec3((120.0 - h) / 60.0, h / 60.0, 0.0)
    : h < 240.0 ? vec3(0.0, (240.0 - h) / 60.0, (h - 120.0) / 60.0)
    : vec3((h - 240.0) / 60.0, 0.0, (360.0 - h) / 60.0);
  c = (1.0 - s + s * min(c, vec3(1.0))) * v;
  rgb[0] = c.x;
  rgb[1] = c.y;
  rgb[2] = c.z;
  return 1.0;
}
//@ hfConvPoint
float $NAME(float x[$0], float vect[$1], float s[$2], float t) {
  vec3 p = vec3(x[0], x[1], x[2]);
  float f = 0.0;
  for (int n = 0; n < $2; n++) {
    vec3 d = vec3(vect[3 * n], vect[3 * n + 1], vect[3 * n + 2]) - p;
    float k = 1.0 + s[n] * s[n] * dot(d, d);
    f += 1.0 / (k * k);
  }
  return f - t;
}
//@ conv_segment
// The kernel's integral along the segment from `begin` to `end` at p; with q2 from the
// squared distance to the end.
float conv_segment(vec3 begin, vec3 end, vec3 p, float s) {
  float l = length(end - begin);
  vec3 d = p - begin;
  float xx = dot(d, (end - begin) / l);
  float d2 = dot(d, d);
  float q2 = 1.0 + s * s * (d2 + l * l - 2.0 * l * xx);
  float pp = 1.0 + s * s * (d2 - xx * xx);
  float root = sqrt(pp);
  return xx / (2.0 * pp * (pp + s * s * xx * xx)) + (l - xx) / (2.0 * pp * q2)
    + (atan(s * xx / root) + atan(s * (l - xx) / root)) / (2.0 * s * pp * root);
}
//@ hfConvLine: conv_segment
float $NAME(float x[$0], float begin[$1], float end[$2], float s[$3], float t) {
  vec3 p = vec3(x[0], x[1], x[2]);
  float f = 0.0;
  for (int n = 0; n < $3; n++) {
    vec3 b = vec3(begin[3 * n], begin[3 * n + 1], begin[3 * n + 2]);
    vec3 e = vec3(end[3 * n], end[3 * n + 1], end[3 * n + 2]);
    f += conv_segment(b, e, p, s[n]);
  }
  return f - t;
}
//@ hfConvCurve: conv_segment
float $NAME(float x[$0], float vect[$1], float s[$2], float t) {
  vec3 p = vec3(x[0], x[1], x[2]);
  float f = 0.0;
  for (int n = 0; n < $2; n++) {
    vec3 b = vec3(vect[3 * n], vect[3 * n + 1], vect[3 * n + 2]);
    vec3 e = vec3(vect[3 * n + 3], vect[3 * n + 4], vect[3 * n + 5]);
    f += conv_segment(b, e, p, s[n]);
  }
  return f - t;
}
//@ hfConvLineR: conv_segment
// S is 1 (or 1/R when R < 1), the sum is clamped at 1, minus the last segment's integral
// at distance R off its start.
float $NAME(float x[$0], float begin[$1], float end[$2], float r) {
  vec3 p = vec3(x[0], x[1], x[2]);
  float s = r < 1.0 ? 1.0 / r : 1.0;
  float f = 0.0, t = 0.0;
  for (int n = 0; n < $2 / 3; n++) {
    vec3 b = vec3(begin[3 * n], begin[3 * n + 1], begin[3 * n + 2]);
    vec3 e = vec3(end[3 * n], end[3 * n + 1], end[3 * n + 2]);
    float l = length(e - b);
    float pt2 = 1.0 + s * s * (r * r);
    float pt = sqrt(pt2);
    t = l / (2.0 * pt2 * (1.0 + s * s * (r * r + l * l))) + atan(s * l / pt) / (2.0 * s * pt2 * pt);
    if (f < 1.0) f = min(f + conv_segment(b, e, p, s), 1.0);
  }
  return f - t;
}
//@ along_and_radial
// p − centre as the coordinate along `axis` and the distance from that axis.
vec2 along_and_radial(float x[3], float c[3], int axis) {
  vec3 d = vec3(x[0] - c[0], x[1] - c[1], x[2] - c[2]);
  return axis == 0 ? vec2(d.x, length(d.yz)) : axis == 1 ? vec2(d.y, length(d.zx)) : vec2(d.z, length(d.xy));
}
//@ d_cone: along_and_radial
// Minus the distance to the double cone of slope r about the axis.
float d_cone(float x[3], float center[3], float r, int axis) {
  vec2 ar = along_and_radial(x, center, axis);
  float t = atan(r);
  return -(ar.y * cos(t) - abs(ar.x) * sin(t));
}
//@ hfDConeX: d_cone
float $NAME(float x[3], float center[3], float r) {
  return d_cone(x, center, r, 0);
}
//@ hfDConeY: d_cone
float $NAME(float x[3], float center[3], float r) {
  return d_cone(x, center, r, 1);
}
//@ hfDConeZ: d_cone
float $NAME(float x[3], float center[3], float r) {
  return d_cone(x, center, r, 2);
}
//@ d_torus: along_and_radial
// r0 minus the distance to the circle of radius R about the axis.
float d_torus(float x[3], float center[3], float R, float r0, int axis) {
  vec2 ar = along_and_radial(x, center, axis);
  return r0 - length(vec2(ar.y - R, ar.x));
}
//@ hfDTorusX: d_torus
float $NAME(float x[3], float center[3], float R, float r0) {
  return d_torus(x, center, R, r0, 0);
}
//@ hfDTorusY: d_torus
float $NAME(float x[3], float center[3], float R, float r0) {
  return d_torus(x, center, R, r0, 1);
}
//@ hfDTorusZ: d_torus
float $NAME(float x[3], float center[3], float R, float r0) {
  return d_torus(x, center, R, r0, 2);
}
//@ hfDCylinder
// R minus the distance to the line through `center` along `u`.
float $NAME(float x[3], float center[3], float u[3], float R) {
  vec3 d = vec3(center[0] - x[0], center[1] - x[1], center[2] - x[2]);
  vec3 dir = vec3(u[0], u[1], u[2]);
  return R - length(cross(dir, d)) / length(dir);
}
//@ hfDBlendUni: blend_union
float $NAME(float f1, float f2, float r) {
  return blend_union(f1, f2, r);
}
//@ hfDBlendInt: blend_intersection
float $NAME(float f1, float f2, float r) {
  return blend_intersection(f1, f2, r);
}
//@ hfSawtooth
// The first n − 1 terms of the Fourier series of a sawtooth (at most 100000).
float $NAME(float t, float n, float a, float freq) {
  float res = 0.5;
  for (int k = 1; k < int(min(trunc(n), 100000.0)); k++) {
    res -= sin(2.0 * 3.14159265358979 * float(k) * freq * t) / float(k);
  }
  return n < 2.0 ? 0.0 : res * (2.0 / (a * 3.14159265358979));
}
//@ arc_integral
// The original's atanh, log((1+z)·sqrt(1/(1−z²))).
float arc_atanh(float z) {
  return log((1.0 + z) * sqrt(1.0 / (1.0 - z * z)));
}
// The kernel's integral over the angle 0..th along the circle of radius r about the origin
// in the z = 0 plane, at p.
float arc_integral(vec3 p, float r, float s, float th) {
  float x = p.x, y = p.y, z = p.z;
  float s2 = s * s, r2 = r * r;
  float a = 2.0 * r * s2;
  float d2 = dot(p, p);
  float b = 1.0 + r2 * s2 + s2 * d2;
  float w = 1.0 + s2 * d2;
  float p2 = -(r2 * r2 * s2 * s2) + 2.0 * r2 * s2 * (s2 * (d2 - 2.0 * z * z) - 1.0) - w * w;
  float p1 = sqrt(abs(p2));
  float p3 = p1 * p2;
  float sn = sin(th), cs = cos(th), tn = tan(th / 2.0);
  float f1 = (b * y) / (x * p2 * (a * x - b)) + (a * (x * x + y * y) * sn - b * y) / (x * p2 * (a * (x * cs + y * sn) - b));
  float f2 = p2 < 0.0
    ? 2.0 * b * (atan(-a * y / p1) + atan((a * y - (a * x + b) * tn) / p1)) / p3
    : 2.0 * b * (arc_atanh(a * y / p1) + arc_atanh(((a * x + b) * tn - a * y) / p1)) / p3;
  return f1 + f2;
}
// v rotated by the angle with cosine c and sine s about the unit axis u.
vec3 arc_rotate(vec3 u, float c, float s, vec3 v) {
  float i = u.x, j = u.y, k = u.z, oc = 1.0 - c;
  return vec3(
    dot(vec3(c + i * i * oc, -(k * s) + i * j * oc, j * s + k * i * oc), v),
    dot(vec3(k * s + i * j * oc, c + j * j * oc, -(i * s) + j * k * oc), v),
    dot(vec3(-(j * s) + k * i * oc, i * s + j * k * oc, c + k * k * oc), v));
}
//@ hfConvArc: arc_integral
// Every call adds 1e-6 to angle[n] and clamps theta[n], as the original.
float $NAME(float x[$0], float center[$1], float radius[$2], inout float theta[$3], float axis[$4], inout float angle[$5], float s[$6], float t) {
  float rd = 3.141592 / 180.0;
  vec3 p = vec3(x[0], x[1], x[2]);
  float f = 0.0;
  for (int n = 0; n < $6; n++) {
    angle[n] += 1e-6;
    vec3 u = vec3(axis[3 * n], axis[3 * n + 1], axis[3 * n + 2]) + 1e-6;
    u /= max(length(u), 1e-6);
    vec3 c = vec3(center[3 * n], center[3 * n + 1], center[3 * n + 2]);
    vec3 local = arc_rotate(u, cos(rd * -angle[n]), sin(rd * -angle[n]), p - c);
    theta[n] = min(theta[n], 360.0);
    if (theta[n] > 180.0) {
      float over = (theta[n] - 180.0) * rd;
      theta[n] = 180.0;
      f += arc_integral(arc_rotate(vec3(0.0, 0.0, 1.0), cos(rd * -180.0), sin(rd * -180.0), local), radius[n], s[n], over);
    }
    f += arc_integral(local, radius[n], s[n], theta[n] * rd);
  }
  return f - t;
}
//@ triangle_integral
// S³ times the kernel's integral over the triangle (a1, a2, a3) at x.
float triangle_integral(vec3 a1, vec3 a2, vec3 a3, float s, vec3 x) {
  float l0 = length(a2 - a1), l1 = length(a3 - a2), l2 = length(a1 - a3);
  vec3 t1 = a1, t2 = a2, t3 = a3;
  // Make a1-a2 the longest side, so that the foot b of the height from a3 lies on it.
  if (l1 >= l2 && l1 > l0) {
    a1 = t2; a2 = t3; a3 = t1;
  } else if (l2 >= l1 && l2 > l0) {
    a1 = t3; a2 = t1; a3 = t2;
  }
  vec3 a21 = a2 - a1;
  vec3 b = a1 - dot(a21, a1 - a3) / dot(a21, a21) * a21;
  vec3 d = x - b;
  float ul = length(a2 - b), vl = length(a3 - b);
  vec3 ue = (a2 - b) / ul, ve = (a3 - b) / vl;
  float d2 = dot(d, d), u = dot(d, ue), v = dot(d, ve);
  float h = vl, e1 = length(a1 - b), e2 = ul;
  float g = v - h;
  float m = e2 * g + u * h;
  float k = u * h - e1 * g;
  float c2 = 1.0 / (s * s) + d2 - u * u;
  float c = sqrt(c2);
  float q = c2 - v * v;
  float w = c2 - 2.0 * v * h + h * h;
  float a = sqrt(e1 * e1 * w + h * h * (q + u * u) - 2.0 * e1 * h * u * g);
  float bb = sqrt(e2 * e2 * w + h * h * (q + u * u) + 2.0 * e2 * h * u * g);
  float n1 = e1 + u, n2 = e2 - u;
  float n3 = e1 * n1 + v * h, n4 = -e1 * u - g * h, n5 = -e2 * n2 - v * h, n6 = -e2 * u + g * h;
  float arc1 = k * (atan(n3 / a) + atan(n4 / a)) / a;
  float arc2 = m * (atan(n5 / bb) + atan(n6 / bb)) / bb;
  float arc3 = v * (atan(n1 / c) + atan(n2 / c)) / c;
  return (arc1 + arc2 + arc3) / (2.0 * q * s);
}
//@ hfConvTriangle: triangle_integral
float $NAME(float x[$0], float vect[$1], float s[$2], float t) {
  vec3 p = vec3(x[0], x[1], x[2]);
  float f = 0.0;
  for (int n = 0; n < $2; n++) {
    int o = 9 * n;
    vec3 a1 = vec3(vect[o], vect[o + 1], vect[o + 2]);
    vec3 a2 = vec3(vect[o + 3], vect[o + 4], vect[o + 5]);
    vec3 a3 = vec3(vect[o + 6], vect[o + 7], vect[o + 8]);
    f += triangle_integral(a1, a2, a3, s[n], p);
  }
  return f - t;
}
//@ hfConvMesh: triangle_integral
// Triangle n has the 1-based vertex numbers tri[3n+1..3n+3] (truncated, clamped to the mesh).
float $NAME(float x[$0], float vect[$1], float tri[$2], float s[$3], float t) {
  vec3 p = vec3(x[0], x[1], x[2]);
  float f = 0.0;
  for (int n = 0; n < $3; n++) {
    vec3 corner[3];
    for (int c = 0; c < 3; c++) {
      int i = clamp(int(tri[3 * n + c]) - 1, 0, $1 / 3 - 1);
      corner[c] = vec3(vect[3 * i], vect[3 * i + 1], vect[3 * i + 2]);
    }
    f += triangle_integral(corner[0], corner[1], corner[2], s[n], p);
  }
  return f - t;
}
//@ bezier_basis: hf_pow
// Bernstein polynomial i of degree count − 1 at t, with C(n, i) as the reference computes it.
float bezier_basis(int count, int i, float t) {
  float c = 1.0;
  for (int k = 0; k < i; k++) c = c * float(count - 1 - k) / float(k + 1);
  return c * hf_pow(1.0 - t, float(count - 1 - i)) * hf_pow(t, float(i));
}
float r_intersection(float f1, float f2) {
  return f1 + f2 - sqrt(f1 * f1 + f2 * f2);
}
//@ hfBezierVolume: bezier_basis
// l, m and n control points along x, z and y, control point (i, j, k) at w[i·m·n + j·n + k].
float $NAME(float x[$0], float l, float m, float n, float bbox[$4], float w[$5]) {
  int cl = clamp(int(l), 0, 21), cm = clamp(int(m), 0, 21), cn = clamp(int(n), 0, 21);
  vec3 p = vec3(x[0], x[1], x[2]);
  vec3 lo = vec3(bbox[0], bbox[1], bbox[2]), hi = vec3(bbox[3], bbox[4], bbox[5]);
  vec3 t = (p - lo) / (hi - lo);
  float value = 0.0;
  for (int i = 0; i < cl; i++) {
    for (int j = 0; j < cm; j++) {
      for (int k = 0; k < cn; k++) {
        int index = i * cm * cn + j * cn + k;
        if (index < $5) value += bezier_basis(cl, i, t.x) * bezier_basis(cm, j, t.z) * bezier_basis(cn, k, t.y) * w[index];
      }
    }
  }
  vec3 inside = (hi - p) * (p - lo);
  return r_intersection(r_intersection(r_intersection(inside.x, inside.y), inside.z), value);
}
//@ hfDEllipsoid
// The distance to the ellipsoid surface, positive inside, by at most 128 Newton steps.
float $NAME(float x[3], float centre[3], float a, float b, float c) {
  if (abs(a) < 1e-6 || abs(b) < 1e-6 || abs(c) < 1e-6) return -1111111111111.0;
  vec3 p = vec3(x[0], x[1], x[2]), o = vec3(centre[0], centre[1], centre[2]);
  vec3 d = p - o;
  vec3 axes2 = vec3(a * a, b * b, c * c);
  vec3 weighted = axes2 * d * d;
  vec3 relative = d / vec3(a, b, c);
  bool inside = dot(relative, relative) < 1.0;
  float t = inside ? 0.0 : max(a, max(b, c)) * length(d);
  for (int i = 0; i < 128; i++) {
    vec3 pqr = t + axes2;
    vec3 sq = pqr * pqr;
    float s = sq.x * sq.y * sq.z - weighted.x * sq.y * sq.z - weighted.y * sq.x * sq.z - weighted.z * sq.x * sq.y;
    if (abs(s) < 1e-6) break;
    float pq = pqr.x * pqr.y, pr = pqr.x * pqr.z, qr = pqr.y * pqr.z;
    float ds = 2.0 * (pqr.x * qr * (qr + pr + pq) - weighted.x * qr * (pqr.y + pqr.z) - weighted.y * pr * (pqr.x + pqr.z)
      - weighted.z * pq * (pqr.x + pqr.y));
    t -= s / ds;
  }
  float distance = length((axes2 * p + t * o) / (t + axes2) - p);
  return inside ? distance : -distance;
}
//@ quartic
// The real roots of polynomials up to degree 4 (Fayolle's quartic.c): each returns how many
// it found, in the order the reference finds them.
float q_signum(float x) {
  return x == 0.0 ? 0.0 : x < 0.0 ? -1.0 : 1.0;
}
float q_cbrt(float v) {
  return sign(v) * pow(abs(v), 1.0 / 3.0);
}
// a / b, with 0/0 = 0 and "overflow" giving ±1e10.
float q_fdiv(float a, float b) {
  if (b == 0.0) return a == 0.0 ? 0.0 : 1e10 * q_signum(a);
  if (a == 0.0) return 0.0;
  if (a + b == a) return 1e10 * q_signum(a) * q_signum(b);
  return a / b;
}
int q_quadratic(float c2, float c1, float c0, out vec2 r) {
  r = vec2(0.0);
  if (c2 == 0.0) {
    if (c1 == 0.0) return 0;
    r.x = q_fdiv(-c0, c1);
    return 1;
  }
  float d = c1 * c1 - 4.0 * c2 * c0;
  if (d == 0.0) {
    r.x = q_fdiv(-c1, 2.0 * c2);
    return 1;
  }
  if (d < 0.0) return 0;
  r = vec2(q_fdiv(-c1 + sqrt(d), 2.0 * c2), q_fdiv(-c1 - sqrt(d), 2.0 * c2));
  return 2;
}
int q_cubic(float c3, float c2, float c1, float c0, out vec3 r) {
  r = vec3(0.0);
  vec2 q2;
  if (c3 == 0.0) {
    int n = q_quadratic(c2, c1, c0, q2);
    r.xy = q2;
    return n;
  }
  if (c2 == 0.0 && c1 == 0.0) {
    r.x = q_cbrt(q_fdiv(-c0, c3));
    return 1;
  }
  if (c0 == 0.0) {
    int n = q_quadratic(c3, c2, c1, q2);
    int count = 1;
    for (int i = 0; i < n; i++) {
      if (q2[i] != 0.0) {
        r[count] = q2[i];
        count++;
      }
    }
    return count;
  }
  float k = 0.0, p = q_fdiv(-c1, c3), q = q_fdiv(-c0, c3);
  if (c2 != 0.0) {
    k = q_fdiv(-c2, 3.0 * c3);
    p = q_fdiv(3.0 * c3 * c1 - c2 * c2, -3.0 * c3 * c3);
    q = q_fdiv(2.0 * c2 * c2 * c2 - 9.0 * c3 * c2 * c1 + 27.0 * c3 * c3 * c0, -27.0 * c3 * c3 * c3);
  }
  float p3 = p * p / 27.0 * p;
  float w = q / 4.0 * q - p3;
  if (w < 0.0) {
    // Three real roots, by the trigonometric method.
    float a = acos(q_fdiv(q, 2.0 * sqrt(p3))) / 3.0;
    float t = sqrt(p * 1.33333333333333);
    r = vec3(t * cos(a) + k, t * cos(a + 2.0943951023932) + k, t * cos(a + 4.1887902047864) + k);
    return 3;
  }
  r.x = w == 0.0 ? 2.0 * q_cbrt(q / 2.0) + k : q_cbrt(q / 2.0 + sqrt(w)) + q_cbrt(q / 2.0 - sqrt(w)) + k;
  return 1;
}
// Ferrari's method: two quadratic factors from the largest root of the resolvent cubic.
int q_quartic(float c4, float c3, float c2, float c1, float c0, out vec4 r) {
  r = vec4(0.0);
  if (c0 == 0.0) {
    vec3 c;
    int n = q_cubic(c4, c3, c2, c1, c);
    int count = 1;
    for (int i = 0; i < n; i++) {
      if (c[i] != 0.0) {
        r[count] = c[i];
        count++;
      }
    }
    return count;
  }
  float a3 = q_fdiv(c3, c4), a2 = q_fdiv(c2, c4), a1 = q_fdiv(c1, c4), a0 = q_fdiv(c0, c4);
  vec3 v;
  int n = q_cubic(-8.0, 4.0 * a2, 8.0 * a0 - 2.0 * a1 * a3, a1 * a1 - a0 * (4.0 * a2 - a3 * a3), v);
  float hi = v.x;
  if (n == 2 && v.y > hi) hi = v.y;
  if (n == 3) hi = max(hi, v.y > v.z ? v.y : v.z);
  if (!(hi * hi > a0)) return 0;
  float b = sqrt(hi * hi - a0);
  float m = q_fdiv(a3 * hi - a1, 2.0 * b);
  vec2 first, second;
  int n1 = q_quadratic(1.0, a3 / 2.0 + m, hi + b, first);
  int n2 = q_quadratic(1.0, a3 / 2.0 - m, hi - b, second);
  int count = 0;
  for (int i = 0; i < n1; i++) {
    r[count] = first[i];
    count++;
  }
  for (int i = 0; i < n2; i++) {
    r[count] = second[i];
    count++;
  }
  return count;
}
//@ blend_union
// max(f1, f2) rounded by circles of radius r within |f1 − f2| ≤ r; 0 where the reference's
// quadratic has no root.
float blend_union(float xt, float yt, float r) {
  if (yt <= xt + r && yt >= xt - r) {
    float b = -2.0 * xt - 4.0 * r - 2.0 * yt;
    float c = xt * xt + yt * yt + r * r + 2.0 * xt * r + 2.0 * yt * r;
    float ds = b * b - 8.0 * c;
    return ds >= 0.0 ? (-b - sqrt(ds)) / 4.0 : 0.0;
  }
  return yt < xt - r ? xt : yt;
}
//@ blend_intersection
// min(f1, f2) rounded by circles of radius r within |f1 − f2| ≤ r.
float blend_intersection(float xt, float yt, float r) {
  if (yt <= xt + r && yt >= xt - r) {
    float b = -2.0 * xt + 4.0 * r - 2.0 * yt;
    float c = xt * xt + yt * yt + r * r - 2.0 * xt * r - 2.0 * yt * r;
    float ds = b * b - 8.0 * c;
    return ds >= 0.0 ? (-b + sqrt(ds)) / 4.0 : 0.0;
  }
  return yt < xt - r ? yt : xt;
}
//@ sardf: quartic blend_union blend_intersection
// The SARDF union and intersection (values below 1e-7 count as 0); 0 where the reference
// faults.
float sardf_union(float xt, float yt, float r, float alpha) {
  const float ZERO = 1e-7;
  if (abs(xt) < ZERO && abs(yt) < ZERO) return 0.0;
  if (abs(xt) < ZERO) return max(yt, 0.0);
  if (abs(yt) < ZERO) return max(xt, 0.0);
  if (!(abs(yt) > ZERO && abs(xt) > ZERO)) return 0.0;
  if (yt > 0.0 && xt < 0.0) return yt;
  if (xt > 0.0 && yt < 0.0) return xt;
  if (xt > 0.0 && yt > 0.0) {
    float t = tan(alpha), gt = xt / yt;
    if (gt < 1.0 / t && gt > t) {
      float aa = t * t + 2.0 * t - 1.0;
      float b = -2.0 * t * (xt + yt);
      float c = xt * xt + yt * yt;
      return aa == 0.0 ? 0.0 : (-b - sqrt(b * b - 4.0 * aa * c)) / (2.0 * aa);
    }
    return gt >= 1.0 / t ? xt : yt;
  }
  float lim2 = (xt + 2.0 * r) * (xt + 2.0 * r) + (yt + 2.0 * r) * (yt + 2.0 * r);
  if (xt >= -r || yt >= -r || (xt >= -2.0 * r && yt >= -2.0 * r && lim2 >= r * r)) {
    float xx = -(xt * xt) / (4.0 * r), yy = -(yt * yt) / (4.0 * r);
    if (xt <= yy && yt <= xx) {
      float sr = sqrt(r);
      vec4 roots;
      int n = q_quartic(1.0, -4.0 * sr, -4.0 * r, -4.0 * sr * (xt + yt), -(xt * xt + yt * yt), roots);
      return n < 2 ? 0.0 : -(roots.y * roots.y);
    }
    return yt > xx ? yt : yy < xt ? xt : 0.0;
  }
  return blend_union(xt, yt, r);
}
float sardf_intersection(float xt, float yt, float r, float alpha) {
  const float ZERO = 1e-7;
  if (abs(xt) < ZERO && abs(yt) < ZERO) return 0.0;
  if (abs(yt) < ZERO) return min(xt, 0.0);
  if (abs(xt) < ZERO) return min(yt, 0.0);
  if (!(abs(yt) > ZERO && abs(xt) > ZERO)) return 0.0;
  if (xt < 0.0 && yt > 0.0) return xt;
  if (yt < 0.0 && xt > 0.0) return yt;
  if (xt > 0.0 && yt > 0.0) {
    float lim = (xt - 2.0 * r) * (xt - 2.0 * r) + (yt - 2.0 * r) * (yt - 2.0 * r);
    if (xt <= r || yt <= r || (xt <= 2.0 * r && yt <= 2.0 * r && lim >= r * r)) {
      float xx = xt * xt / (4.0 * r), yy = yt * yt / (4.0 * r);
      if (xx <= yt && yy <= xt) {
        float sr = sqrt(r);
        vec4 roots;
        int n = q_quartic(1.0, -4.0 * sr, -4.0 * r, 4.0 * (xt + yt) * sr, -(xt * xt + yt * yt), roots);
        return n < 2 ? 0.0 : roots.y * roots.y;
      }
      return xx > yt ? yt : yy > xt ? xt : 0.0;
    }
    return blend_intersection(xt, yt, r);
  }
  float t = tan(alpha), gt = xt / yt;
  if (gt < 1.0 / t && gt > t) {
    float aa = 1.0 - t * t - 2.0 * t;
    float b = 2.0 * t * (xt + yt);
    float c = -xt * xt - yt * yt;
    return aa == 0.0 ? 0.0 : (-b - sqrt(b * b - 4.0 * aa * c)) / (2.0 * aa);
  }
  return gt >= 1.0 / t ? xt : yt;
}
//@ hfDUni: sardf
float $NAME(float f1, float f2, float r, float alpha) {
  return sardf_union(f1, f2, r, alpha);
}
//@ hfDInt: sardf
float $NAME(float f1, float f2, float r, float alpha) {
  return sardf_intersection(f1, f2, r, alpha);
}
//@ hfDSub: sardf
float $NAME(float f1, float f2, float r, float alpha) {
  return sardf_intersection(f1, -f2, r, alpha);
}
