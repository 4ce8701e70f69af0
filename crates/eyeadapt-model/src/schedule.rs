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

/// Elements per parallel task of [`map`].
const MAP_CHUNK: usize = 1 << 14;

/// Map every element of `input` to a new vector in parallel. Each task runs a plain loop over its chunk (which the
/// compiler vectorizes where `f` allows; an element-by-element parallel collect does not).
pub fn map<A: Sync, B: Send + Copy + Default>(input: &[A], f: impl Fn(&A) -> B + Sync) -> Vec<B> {
    let mut out = vec![B::default(); input.len()];
    out.par_chunks_mut(MAP_CHUNK).zip(input.par_chunks(MAP_CHUNK)).for_each(|(o, i)| {
        for (o, i) in o.iter_mut().zip(i) {
            *o = f(i);
        }
    });
    out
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
