//@ noise3
// Perlin's noise3 with the tables of hyperfun::library::perlin: filled as the original does,
// from glibc's rand() after srand(1) (an additive lagged-Fibonacci generator seeded by
// Park-Miller, its first 310 outputs discarded).
const PERLIN = (() => {
  const r = new Uint32Array(34);
  r[0] = 1;
  for (let i = 1; i < 31; i++) {
    const prev = r[i - 1] | 0;
    let word = 16807 * (prev % 127773) - 2836 * Math.trunc(prev / 127773);
    if (word < 0) word += 2147483647;
    r[i] = word;
  }
  for (let i = 31; i < 34; i++) r[i] = r[i - 31];
  let k = 34;
  const step = () => {
    const word = (r[(k + 3) % 34] + r[(k + 31) % 34]) >>> 0;
    r[k % 34] = word;
    k++;
    return word;
  };
  for (let i = 34; i < 344; i++) step();
  const rand = () => step() >>> 1;
  const component = () => ((rand() % 512) - 256) / 256;
  const perm = new Int32Array(514);
  const grad = new Float64Array(514 * 3);
  for (let i = 0; i < 256; i++) {
    perm[i] = i;
    // The original also draws 1-D and 2-D gradients here.
    for (let j = 0; j < 3; j++) component();
    const g0 = component(), g1 = component(), g2 = component();
    const length = Math.sqrt(g0 * g0 + g1 * g1 + g2 * g2);
    grad[3 * i] = g0 / length;
    grad[3 * i + 1] = g1 / length;
    grad[3 * i + 2] = g2 / length;
  }
  for (let i = 255; i > 0; i--) {
    const j = rand() % 256;
    const t = perm[i];
    perm[i] = perm[j];
    perm[j] = t;
  }
  for (let i = 0; i < 258; i++) {
    perm[256 + i] = perm[i];
    for (let c = 0; c < 3; c++) grad[3 * (256 + i) + c] = grad[3 * i + c];
  }
  return { perm, grad };
})();

// The lattice cell of one coordinate: [b0, b1, r0, r1]; the integer part truncates.
function perlin_cell(v) {
  const t = v + 4096;
  const whole = Math.trunc(t);
  const b0 = ((whole % 256) | 0) & 255;
  const r0 = t - whole;
  return [b0, (b0 + 1) % 256, r0, r0 - 1];
}

function noise3(x, y, z) {
  const { perm, grad } = PERLIN;
  const [bx0, bx1, rx0, rx1] = perlin_cell(x);
  const [by0, by1, ry0, ry1] = perlin_cell(y);
  const [bz0, bz1, rz0, rz1] = perlin_cell(z);
  const i = perm[bx0], j = perm[bx1];
  const b00 = perm[i + by0], b10 = perm[j + by0], b01 = perm[i + by1], b11 = perm[j + by1];
  const curve = (t) => t * t * (3 - 2 * t);
  const lerp = (t, a, b) => a + t * (b - a);
  const sx = curve(rx0), sy = curve(ry0), sz = curve(rz0);
  const at = (corner, rx, ry, rz) => rx * grad[3 * corner] + ry * grad[3 * corner + 1] + rz * grad[3 * corner + 2];
  const layer = (bz, rz) => {
    const a = lerp(sx, at(b00 + bz, rx0, ry0, rz), at(b10 + bz, rx1, ry0, rz));
    const b = lerp(sx, at(b01 + bz, rx0, ry1, rz), at(b11 + bz, rx1, ry1, rz));
    return lerp(sy, a, b);
  };
  return lerp(sz, layer(bz0, rz0), layer(bz1, rz1));
}
