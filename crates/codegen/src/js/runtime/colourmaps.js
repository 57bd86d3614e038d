//@ normalise
// (v - lo) / (hi - lo); equal bounds are a fault (null).
function normalise(v, lo, hi) {
  const range = hi - lo;
  return range === 0 ? null : (v - lo) / range;
}
//@ hfA_Spline: normalise
// A Catmull-Rom spline through knots of s.length items each, at (v - vmin)/(vmax - vmin).
function hfA_Spline(s, knots, v, vmin, vmax) {
  let x = normalise(v, vmin, vmax);
  if (x === null) return null;
  const n = s.length;
  const count = Math.floor(knots.length / n);
  if (x < 0) {
    for (let i = 0; i < n; i++) s[i] = knots[i];
  } else if (x > 1) {
    for (let i = 0; i < n; i++) s[i] = knots[(count - 1) * n + i];
  } else {
    const spans = count - 3;
    x *= spans;
    // Rust's `as i64`: NaN is 0.
    let span = x !== x ? 0 : Math.trunc(x);
    // At x = 1 exactly the original steps back three spans.
    if (span >= spans) span = spans - 3;
    if (span < 0) return null;
    x -= span;
    const first = span * n;
    for (let i = 0; i < n; i++) {
      const k0 = knots[first + i], k1 = knots[first + n + i], k2 = knots[first + 2 * n + i], k3 = knots[first + 3 * n + i];
      const c0 = -0.5 * k0 + 1.5 * k1 + -1.5 * k2 + 0.5 * k3;
      const c1 = 1 * k0 + -2.5 * k1 + 2 * k2 + -0.5 * k3;
      const c2 = -0.5 * k0 + 0 * k1 + 0.5 * k2 + 0 * k3;
      const c3 = 0 * k0 + 1 * k1 + 0 * k2 + 0 * k3;
      s[i] = ((c0 * x + c1) * x + c2) * x + c3;
    }
  }
  return 1;
}
//@ lookup_table
// The colour of the interval entries[i] <= t < entries[i+1], constant or blended towards
// colour i+1; below the first entry, as past the last, the last colour.
function lookup_table(t, out, colormap, entries, smooth) {
  const dim = out.length;
  let filled = false;
  if (t < entries[0]) {
    for (let j = 0; j < dim; j++) out[j] = colormap[j];
  } else {
    for (let i = 0; i + 1 < entries.length; i++) {
      if (t >= entries[i] && t < entries[i + 1]) {
        filled = true;
        if (smooth) {
          const l = (t - entries[i]) / (entries[i + 1] - entries[i]);
          for (let j = 0; j < dim; j++) out[j] = (1 - l) * colormap[dim * i + j] + l * colormap[dim * (i + 1) + j];
        } else {
          for (let j = 0; j < dim; j++) out[j] = colormap[dim * i + j];
        }
        break;
      }
    }
  }
  if (!filled) {
    const last = entries.length - 1;
    for (let j = 0; j < dim; j++) out[j] = colormap[dim * last + j];
  }
  return 1;
}
//@ hfA_LookUpTable: lookup_table
function hfA_LookUpTable(t, out, colormap, entries) {
  return lookup_table(t, out, colormap, entries, false);
}
//@ hfA_SmoothLookUpTable: lookup_table
function hfA_SmoothLookUpTable(t, out, colormap, entries) {
  return lookup_table(t, out, colormap, entries, true);
}
//@ hfA_RGBToHSV
// Hue in degrees 0..360, saturation and value as the inputs' scale.
function hfA_RGBToHSV(rgb, hsv) {
  const [r, g, b] = rgb;
  const min = (a, b) => (a < b ? a : b);
  const max = (a, b) => (a > b ? a : b);
  const lo = min(r, min(g, b)), hi = max(r, max(g, b));
  const delta = hi - lo;
  const s = hi > 0 ? delta / hi : 0;
  let h = 0;
  if (delta > 0) {
    if (hi === r && hi !== g) h += (g - b) / delta;
    if (hi === g && hi !== b) h += 2 + (b - r) / delta;
    if (hi === b && hi !== r) h += 4 + (r - g) / delta;
    h *= 60;
  }
  hsv[0] = h;
  hsv[1] = s;
  hsv[2] = hi;
  return 1;
}
//@ hfA_HSVToRGB
// The inverse of hfA_RGBToHSV. The hue is brought into 0..360 by adding or subtracting 360
// up to 1024 turns, beyond by the remainder at once; an infinite hue is a fault.
function hfA_HSVToRGB(hsv, rgb) {
  let h = hsv[0];
  const s = hsv[1], v = hsv[2];
  if (h === Infinity || h === -Infinity) return null;
  if (Math.abs(h) > 360 * 1024) {
    h %= 360;
    if (h < 0) h += 360;
  } else {
    while (h < 0) h += 360;
    while (h > 360) h -= 360;
  }
  let r, g, b;
  if (h < 120) {
    r = (120 - h) / 60; g = h / 60; b = 0;
  } else if (h < 240) {
    r = 0; g = (240 - h) / 60; b = (h - 120) / 60;
  } else {
    r = (h - 240) / 60; g = 0; b = (360 - h) / 60;
  }
  // c < 1 ? c : 1, so NaN becomes 1 as in the original.
  const blend = (c) => (1 - s + s * (c < 1 ? c : 1)) * v;
  rgb[0] = blend(r);
  rgb[1] = blend(g);
  rgb[2] = blend(b);
  return 1;
}
