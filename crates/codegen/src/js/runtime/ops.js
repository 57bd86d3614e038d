//@ hf_round
// HF_round: half up (2.5 -> 3, -2.5 -> -2).
function hf_round(v) {
  const c = Math.ceil(v);
  return c - v > 0.5 ? c - 1 : c;
}
//@ hf_min
// Rust's f64::min: a NaN operand gives the other one.
function hf_min(a, b) {
  return a < b || b !== b ? a : b;
}
//@ hf_max
// Rust's f64::max: a NaN operand gives the other one.
function hf_max(a, b) {
  return a > b || b !== b ? a : b;
}
//@ hf_pow
// C's pow: 1 ^ y and (-1) ^ ±Infinity are 1, where Math.pow gives NaN.
function hf_pow(a, b) {
  return a === 1 || (a === -1 && (b === Infinity || b === -Infinity)) ? 1 : Math.pow(a, b);
}
//@ hf_truth
// HyperFun truth: |v| >= 1e-6 (NaN is false).
function hf_truth(v) {
  return Math.abs(v) >= 1e-6;
}
