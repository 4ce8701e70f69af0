//! The memory-bound floor for the benchmark script: one pass that reads and writes f32 RGB (a scale by a constant)
//! over a 16 MP frame, on all threads; prints milliseconds per megapixel (best of 10).

use rayon::prelude::*;
use std::time::Instant;

fn main() {
    let n = 16 << 20;
    let src = vec![[1.0f32, 2.0, 3.0]; n];
    let mut dst = vec![[0.0f32; 3]; n];
    let mut best = f64::MAX;
    for _ in 0..10 {
        let t = Instant::now();
        dst.par_chunks_mut(1 << 14).zip(src.par_chunks(1 << 14)).for_each(|(d, s)| {
            d.iter_mut().zip(s).for_each(|(d, s)| *d = s.map(|c| c * 0.5));
        });
        best = best.min(t.elapsed().as_secs_f64());
        std::hint::black_box(&dst);
    }
    println!("{:.3}", best * 1e3 / (n as f64 / 1e6));
}
