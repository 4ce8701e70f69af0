//! How the per-pixel passes run: the one place in the model that knows about threads.
//!
//! Every pass splits its output into rows (or grid lines) that rayon may hand to any thread; each output element
//! depends only on the input, never on the order of work, so the result is bit-identical for any thread count.
//! The number of threads is the caller's choice (a rayon pool, e.g. `--threads` in the CLI).

use rayon::prelude::*;

/// Run `f(row_index, row)` on every `width`-long row of `out`, in parallel.
pub fn for_each_row<T: Send>(out: &mut [T], width: usize, f: impl Fn(usize, &mut [T]) + Sync) {
    out.par_chunks_mut(width.max(1)).enumerate().for_each(|(y, row)| f(y, row));
}

/// Map every element of `input` to `out` in parallel (`out.len() == input.len()`).
pub fn map_into<A: Sync, B: Send>(input: &[A], out: &mut [B], f: impl Fn(&A) -> B + Sync) {
    const CHUNK: usize = 4096;
    out.par_chunks_mut(CHUNK)
        .zip(input.par_chunks(CHUNK))
        .for_each(|(o, i)| o.iter_mut().zip(i).for_each(|(o, i)| *o = f(i)));
}

/// Map every element of `input` to a new vector in parallel.
pub fn map<A: Sync, B: Send + Default + Clone>(input: &[A], f: impl Fn(&A) -> B + Sync) -> Vec<B> {
    let mut out = vec![B::default(); input.len()];
    map_into(input, &mut out, f);
    out
}

/// Run `f(row_index, row_a, row_b)` on every pair of `width`-long rows of `a` and `b` (same number of rows), in
/// parallel.
pub fn for_each_row_pair<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    width: usize,
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync,
) {
    let w = width.max(1);
    a.par_chunks_mut(w).zip(b.par_chunks_mut(w)).enumerate().for_each(|(y, (ra, rb))| f(y, ra, rb));
}
