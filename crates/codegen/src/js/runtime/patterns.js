//@ c_int
// C's (int)v as a double: truncated toward zero, never -0.
function c_int(v) {
  return Math.trunc(v) + 0;
}
//@ gardner
// Gardner's solid noise with amplitude 1 at (x, y, z), scaled from its range
// ±(2.17/1.17)³ onto 0..1.
function gardner(x, y, z, phase, freq) {
  const ax = freq * x, ay = freq * y, az = freq * z;
  const sx = Math.sin(ax), sy = Math.sin(ay), sz = Math.sin(az);
  const second = 1 / 1.17;
  const seriesX = sx + second * Math.sin(ax / 1.35 + phase * sz);
  const seriesY = sy + second * Math.sin(ay / 1.35 + phase * sx);
  const seriesZ = sz + second * Math.sin(az / 1.35 + phase * sy);
  const product = seriesX * seriesY * seriesZ;
  const low = hf_pow(-(2.17 / 1.17), 3);
  return (product - low) / (-low - low);
}
//@ hfA_NoiseG: gardner hf_pow
function hfA_NoiseG(x, freq, phase) {
  return gardner(x[0], x[1], x[2], phase, freq);
}
//@ store_end_marker
// The original stores 1.1 at colours[n], n the number of thresholds, where that item exists.
function store_end_marker(colours, thresholds) {
  if (thresholds.length < colours.length) colours[thresholds.length] = 1.1;
}
//@ band_colour
// out = colour i for each band thresholds[i] <= v < thresholds[i+1]; the first band wins
// with firstOnly, else the last.
function band_colour(v, out, colours, thresholds, firstOnly) {
  const dim = out.length;
  for (let i = 0; i + 1 < thresholds.length; i++) {
    if (v >= thresholds[i] && v < thresholds[i + 1]) {
      for (let j = 0; j < dim; j++) out[j] = colours[dim * i + j];
      if (firstOnly) break;
    }
  }
}
//@ hfA_Circles: store_end_marker band_colour
function hfA_Circles(x, out, colours, thresholds) {
  store_end_marker(colours, thresholds);
  const v = Math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) % 1;
  band_colour(v, out, colours, thresholds, true);
  return 1;
}
//@ hfA_Crackles: gardner hf_pow c_int store_end_marker band_colour
function hfA_Crackles(x, out, freq, colours, thresholds) {
  store_end_marker(colours, thresholds);
  const [px, py, pz] = x;
  const phase = (Math.sqrt(px * px) + Math.sqrt(py * py) + Math.sqrt(pz * pz)) / 3;
  const signed = (a, b, c) => -1 + gardner(a, b, c, phase, freq) * 2;
  const v = signed(px, px, pz) + signed(py, py, px) + signed(pz, pz, py);
  // (1 + sin 2πk/1000)/2 for k the first three decimals of the fractional part.
  const k = c_int((v - Math.floor(v)) * 1000);
  band_colour((1 + Math.sin(k * 2 * Math.PI / 1000)) / 2, out, colours, thresholds, false);
  return 1;
}
//@ hfA_CheckerBoard
function hfA_CheckerBoard(x, block, gap, out, cBlock, cGap) {
  let inside = true;
  for (let axis = 0; axis < 3; axis++) {
    const period = gap[axis] + block[axis];
    if (period === 0) return null;
    const low = period * Math.floor(x[axis] / period);
    const high = low + block[axis];
    inside = inside && x[axis] > low && x[axis] < high;
  }
  if (cBlock.length === cGap.length) {
    const colour = inside ? cBlock : cGap;
    for (let j = 0; j < colour.length; j++) out[j] = colour[j];
  }
  return 1;
}
//@ hfA_NoiseP: noise3
function hfA_NoiseP(x) {
  return noise3(x[0], x[1], x[2]);
}
//@ hfA_Turbulence: noise3
// Σ |2·noise3(x·f) - 1| / f over f = freq, freq/2, ... while f >= 1.
function hfA_Turbulence(x, freq) {
  if (freq === Infinity) return null;
  let t = 0;
  while (freq >= 1) {
    t += Math.abs(2 * noise3(x[0] * freq, x[1] * freq, x[2] * freq) - 1) / freq;
    freq /= 2;
  }
  return t;
}
