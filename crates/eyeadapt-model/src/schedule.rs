//! How the per-pixel passes run, in parallel. Threads live here and in one other place: the bilateral grid
//! (`filter/grid.rs`) runs its own parallel loops over grid columns, pixel rows and cell bands, since their shapes
//! are the grid's own. The glare's FFT passes ([`crate::glare`]) run through [`for_each_row_block`] here.
//!
//! Every pass splits its output into rows (or grid lines) that rayon may hand to any thread; each output element
//! depends only on the input, never on the order of work, so the result is bit-identical for any thread count (the
//! grid follows the same rule). The number of threads is the caller's choice (a rayon pool, e.g. `--threads` in the
//! CLI).
//!
//! The io crate's per-pixel conversions (the SDR encoder's codes, the HDR PNG's display light) run through
//! [`for_each_row`] too, rather than a scheduler of their own: the model is the crate every other one depends on, so
//! one rule (rows to any thread, results independent of the order) and one pool serve the whole pipeline.

use rayon::prelude::*;

/// Run `f(row_index, row)` on every `width`-long row of `out`, in parallel.
pub fn for_each_row<T: Send>(out: &mut [T], width: usize, f: impl Fn(usize, &mut [T]) + Sync) {
    out.par_chunks_mut(width.max(1)).enumerate().for_each(|(y, row)| f(y, row));
}

/// Elements per parallel task of [`bounds`] and [`chunk_folds`].
const CHUNK: usize = 1 << 14;

/// `fold` over fixed chunks of `items` in parallel, one result per chunk in order: the caller combines them in that
/// order, so a sum is the same for any thread count (the chunks do not depend on the threads).
pub fn chunk_folds<T: Sync, S: Send>(items: &[T], fold: impl Fn(&[T]) -> S + Sync) -> Vec<S> {
    items.par_chunks(CHUNK).map(&fold).collect()
}

/// The least and the greatest of `values` in parallel, NaN ignored (`(f32::MAX, f32::MIN)` when there is none).
/// Each task keeps eight running bounds, which the compiler turns into vector minima and maxima (an element-by-element
/// parallel fold does not vectorize).
pub fn bounds(values: &[f32]) -> (f32, f32) {
    const LANES: usize = 8;
    let merge = |(a, b): (f32, f32), (c, d): (f32, f32)| (a.min(c), b.max(d));
    values
        .par_chunks(CHUNK)
        .map(|chunk| {
            let (mut lo, mut hi) = ([f32::MAX; LANES], [f32::MIN; LANES]);
            let lanes = chunk.chunks_exact(LANES);
            let rest = lanes.remainder().iter().fold((f32::MAX, f32::MIN), |acc, &v| merge(acc, (v, v)));
            for group in lanes {
                for k in 0..LANES {
                    // Comparisons, not f32::min/max: those keep a NaN out at a cost the vector code pays per lane;
                    // a comparison with NaN is false, so NaN is skipped either way.
                    if group[k] < lo[k] {
                        lo[k] = group[k];
                    }
                    if group[k] > hi[k] {
                        hi[k] = group[k];
                    }
                }
            }
            lo.iter().zip(&hi).fold(rest, |acc, (&l, &h)| merge(acc, (l, h)))
        })
        .reduce(|| (f32::MAX, f32::MIN), merge)
}

/// Run `f(first_row, rows)` on bands of `width`-long rows of `out`, a few bands per thread, in parallel: for passes
/// that keep a scratch buffer per band (made by `init`, reused for every row of the band).
pub fn for_each_band<T: Send, S>(
    out: &mut [T],
    width: usize,
    init: impl Fn() -> S + Sync,
    f: impl Fn(&mut S, usize, &mut [T]) + Sync,
) {
    let w = width.max(1);
    let rows = out.len() / w;
    let band = rows.div_ceil(4 * rayon::current_num_threads()).max(1);
    out.par_chunks_mut(band * w).enumerate().for_each(|(k, chunk)| {
        let mut scratch = init();
        for (j, row) in chunk.chunks_mut(w).enumerate() {
            f(&mut scratch, k * band + j, row);
        }
    });
}

/// Run `f(scratch, first_row, rows)` on blocks of `block` `width`-long rows of `out` (the last block may be shorter),
/// in parallel, with a scratch value per task (made by `init`): for passes that gather a few rows' worth of input at
/// a time (the glare's FFT passes, [`crate::glare`], read a block of rows or columns of a spectrum at once).
pub fn for_each_row_block<T: Send, S>(
    out: &mut [T],
    width: usize,
    block: usize,
    init: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut S, usize, &mut [T]) + Sync + Send,
) {
    let (w, block) = (width.max(1), block.max(1));
    out.par_chunks_mut(block * w).enumerate().for_each_init(init, |s, (k, rows)| f(s, k * block, rows));
}

/// Run `f(row_index, row_a, row_b)` on every pair of `width`-long rows of `a` and `b` (same number of rows), in
/// parallel.
pub fn for_each_row_pair<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    width: usize,
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync + Send,
) {
    for_each_row_pair_with(a, b, width, || (), move |_, y, ra, rb| f(y, ra, rb));
}

/// [`for_each_row_pair`] with a scratch value per task (made by `init`, reused for every row the task takes).
pub fn for_each_row_pair_with<A: Send, B: Send, S>(
    a: &mut [A],
    b: &mut [B],
    width: usize,
    init: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut S, usize, &mut [A], &mut [B]) + Sync + Send,
) {
    let w = width.max(1);
    a.par_chunks_mut(w).zip(b.par_chunks_mut(w)).enumerate().for_each_init(init, |s, (y, (ra, rb))| f(s, y, ra, rb));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_match_a_plain_fold_at_every_length() {
        // Lengths around the lane count and the chunk size, a NaN and the extremes at the ends and in a remainder.
        for n in [0, 1, 7, 8, 9, 100, CHUNK - 1, CHUNK, CHUNK + 9, 3 * CHUNK + 5] {
            let mut v: Vec<f32> = (0..n).map(|i| ((i * 7919) % 1000) as f32 * 0.5 + 1.0).collect();
            if n > 2 {
                v[n / 2] = f32::NAN;
                v[n - 1] = -3.0;
                v[0] = 1e9;
            }
            let plain = v.iter().fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            assert_eq!(bounds(&v), plain, "length {n}");
        }
    }
}
