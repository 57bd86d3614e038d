//! Bit rows: the sign masks of planes and blocks are rows of `u64` words, bit `x` for point or
//! block `x`; these set ranges of them and walk their set bits and runs.

/// Sets or clears bits `from..to`.
pub(crate) fn set_bits(bits: &mut [u64], from: usize, to: usize, on: bool) {
    let mut i = from;
    while i < to {
        let n = (64 - i % 64).min(to - i);
        let mask = (!0u64 >> (64 - n)) << (i % 64);
        if on {
            bits[i / 64] |= mask;
        } else {
            bits[i / 64] &= !mask;
        }
        i += n;
    }
}

/// Calls `f(b0, b1)` for each maximal run `b0..b1` of set bits.
pub(crate) fn for_each_run(bits: &[u64], mut f: impl FnMut(usize, usize)) {
    let mut run: Option<(usize, usize)> = None;
    for_each_word(
        bits.len(),
        |i| bits[i],
        |b| match &mut run {
            Some((_, end)) if *end == b => *end = b + 1,
            _ => {
                if let Some((b0, b1)) = run.replace((b, b + 1)) {
                    f(b0, b1);
                }
            }
        },
    );
    if let Some((b0, b1)) = run {
        f(b0, b1);
    }
}

/// The bits of `row` shifted down by one, word `i`: bit x says whether point x + 1 is inside.
pub(crate) fn row_bit_shift(row: &[u64], i: usize) -> u64 {
    row[i] >> 1 | row.get(i + 1).map_or(0, |v| v << 63)
}

/// Calls `f(x)` for each bit x where `row` and `other` differ.
pub(crate) fn for_each_bit(row: &[u64], other: impl Fn(usize) -> u64, mut f: impl FnMut(usize)) {
    for_each_word(row.len(), |i| row[i] ^ other(i), &mut f);
}

/// Calls `f(x)` for each set bit x of the words `word(0..words)`.
pub(crate) fn for_each_word(words: usize, word: impl Fn(usize) -> u64, mut f: impl FnMut(usize)) {
    for i in 0..words {
        let mut bits = word(i);
        while bits != 0 {
            f(i * 64 + bits.trailing_zeros() as usize);
            bits &= bits - 1;
        }
    }
}
