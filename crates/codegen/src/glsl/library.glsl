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
vec3 perlin_cell(float v) {
  float whole = floor(v);
  return vec3(float(int(mod(whole, 256.0))), 0.0, v - whole);
}
float perlin_at(int corner, float rx, float ry, float rz) {
  vec3 q = PERLIN_GRAD[corner];
  return rx * q.x + ry * q.y + rz * q.z;
}
float noise3(float x, float y, float z) {
  vec3 cx = perlin_cell(x), cy = perlin_cell(y), cz = perlin_cell(z);
  int bx0 = int(cx.x), by0 = int(cy.x), bz0 = int(cz.x);
  int bx1 = (bx0 + 1) % 256, by1 = (by0 + 1) % 256, bz1 = (bz0 + 1) % 256;
  float rx0 = cx.z, ry0 = cy.z, rz0 = cz.z;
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
//@ hfDConeX: along_and_radial
float $NAME(float x[3], float center[3], float r) {
  vec2 ar = along_and_radial(x, center, 0);
  float t = atan(r);
  return -(ar.y * cos(t) - abs(ar.x) * sin(t));
}
//@ hfDConeY: along_and_radial
float $NAME(float x[3], float center[3], float r) {
  vec2 ar = along_and_radial(x, center, 1);
  float t = atan(r);
  return -(ar.y * cos(t) - abs(ar.x) * sin(t));
}
//@ hfDConeZ: along_and_radial
float $NAME(float x[3], float center[3], float r) {
  vec2 ar = along_and_radial(x, center, 2);
  float t = atan(r);
  return -(ar.y * cos(t) - abs(ar.x) * sin(t));
}
//@ hfDTorusX: along_and_radial
float $NAME(float x[3], float center[3], float R, float r0) {
  vec2 ar = along_and_radial(x, center, 0);
  return r0 - length(vec2(ar.y - R, ar.x));
}
//@ hfDTorusY: along_and_radial
float $NAME(float x[3], float center[3], float R, float r0) {
  vec2 ar = along_and_radial(x, center, 1);
  return r0 - length(vec2(ar.y - R, ar.x));
}
//@ hfDTorusZ: along_and_radial
float $NAME(float x[3], float center[3], float R, float r0) {
  vec2 ar = along_and_radial(x, center, 2);
  return r0 - length(vec2(ar.y - R, ar.x));
}
//@ hfDCylinder
// R minus the distance to the line through `center` along `u`.
float $NAME(float x[3], float center[3], float u[3], float R) {
  vec3 d = vec3(center[0] - x[0], center[1] - x[1], center[2] - x[2]);
  vec3 dir = vec3(u[0], u[1], u[2]);
  return R - length(cross(dir, d)) / length(dir);
}
//@ hfDBlendUni
// max(f1, f2) rounded by circles of radius r within |f1 − f2| ≤ r.
float $NAME(float xt, float yt, float r) {
  if (yt <= xt + r && yt >= xt - r) {
    float b = -2.0 * xt - 4.0 * r - 2.0 * yt;
    float c = xt * xt + yt * yt + r * r + 2.0 * xt * r + 2.0 * yt * r;
    float ds = b * b - 8.0 * c;
    return ds >= 0.0 ? (-b - sqrt(ds)) / 4.0 : 0.0;
  }
  return yt < xt - r ? xt : yt;
}
//@ hfDBlendInt
// min(f1, f2) rounded by circles of radius r within |f1 − f2| ≤ r.
float $NAME(float xt, float yt, float r) {
  if (yt <= xt + r && yt >= xt - r) {
    float b = -2.0 * xt + 4.0 * r - 2.0 * yt;
    float c = xt * xt + yt * yt + r * r - 2.0 * xt * r - 2.0 * yt * r;
    float ds = b * b - 8.0 * c;
    return ds >= 0.0 ? (-b + sqrt(ds)) / 4.0 : 0.0;
  }
  return yt < xt - r ? yt : xt;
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
