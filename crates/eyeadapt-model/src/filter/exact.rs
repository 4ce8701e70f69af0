//! The reference: Eq. (8)-(10) by brute force over a window of 3 `sigma_s`, O(N sigma_s²). Eq. (10)'s exponential
//! is [`fastmath::exp`] (within 2e-7 relative), summed in f32 over a row of the window and in f64 over the rows.

use super::{AdaptationFilter, BilateralKernel};
use crate::fastmath;
use crate::frame::Plane;
use crate::schedule;

/// Pairs whose range exponent `q = (I_p - I_s)² / (2 sigma_g²)` of Eq. (10) exceeds this are skipped: their weight,
/// below 1e-13 against the centre's 1, changes no f32 result.
pub const MAX_RANGE_EXPONENT: f32 = 30.0;

/// The bilateral filter of Eq. (8)-(10), computed pixel by pixel: the reference for every faster strategy.
#[derive(Clone, Copy, Debug, Default)]
pub struct Exact;

impl AdaptationFilter for Exact {
    fn name(&self) -> &'static str {
        "exact"
    }

    fn filter(&self, luminance: &Plane, kernel: &BilateralKernel) -> Plane {
        filter_until(luminance, kernel, &|| false)
    }
}

/// [`Exact`] for a caller that may stop wanting the result: `stop` is asked before each row, and once it says so the
/// rows left are not filtered (each keeps its own luminance, `I_A = I`), so a run of minutes ends within a row. The
/// result is then not Eq. (8)-(10)'s and the caller discards it: the viewer, for a page that asked for another
/// picture or was closed.
pub struct Stoppable<'a> {
    /// Whether the result is still wanted: `true` stops the filter.
    pub stop: &'a (dyn Fn() -> bool + Sync),
}

impl AdaptationFilter for Stoppable<'_> {
    fn name(&self) -> &'static str {
        "exact"
    }

    fn filter(&self, luminance: &Plane, kernel: &BilateralKernel) -> Plane {
        filter_until(luminance, kernel, self.stop)
    }
}

/// Eq. (8)-(10) at every pixel, each row unless `stop` says so before it.
fn filter_until(luminance: &Plane, kernel: &BilateralKernel, stop: &(dyn Fn() -> bool + Sync)) -> Plane {
    let (w, h) = (luminance.width(), luminance.height());
    // No two pixels are more than max(w, h) - 1 apart, so a wider window needs no more weights (fuzz/cli:
    // `--sigma-s-px 3.4e38` asked for a table of usize::MAX + 1 of them: capacity overflow).
    let r = kernel.spatial_radius().min(w.max(h));
    let f: Vec<f32> = (0..=r).map(|d| kernel.spatial_weight((d * d) as f32)).collect();
    // The spatial weights of one row of the window, `f[|k - r|]` at `k`: the weights of the pixels `x0..x1`
    // around `x` are the contiguous slice from `x0 + r - x`, so the inner loop runs over two slices in step.
    let across: Vec<f32> = (0..=2 * r).map(|k| f[k.abs_diff(r)]).collect();
    let values = luminance.values();
    let mut out = vec![0.0f32; w * h];
    schedule::for_each_row(&mut out, w, |y, row| {
        if stop() {
            row.copy_from_slice(&values[y * w..(y + 1) * w]);
            return;
        }
        let (y0, y1) = (y.saturating_sub(r), (y + r + 1).min(h));
        for (x, o) in row.iter_mut().enumerate() {
            let (x0, x1) = (x.saturating_sub(r), (x + r + 1).min(w));
            let i_s = values[y * w + x];
            let sigma_g = kernel.sigma_g_relative * i_s;
            let inv = 1.0 / (2.0 * sigma_g * sigma_g);
            let fx = &across[x0 + r - x..x1 + r - x];
            let (mut sum, mut k) = (0.0f64, 0.0f64);
            for py in y0..y1 {
                // The row's sums are f32 (at most 2r + 1 terms), the window's f64.
                let (row_sum, row_k) = row_sums(&values[py * w + x0..py * w + x1], fx, i_s, inv);
                let fy = f64::from(f[py.abs_diff(y)]);
                sum += fy * f64::from(row_sum);
                k += fy * f64::from(row_k);
            }
            *o = (sum / k) as f32;
        }
    });
    Plane::new(w, h, out).expect("same size as the input")
}

/// Lanes of the row sums: eight f32 partial sums, which the compiler keeps in one vector register.
const LANES: usize = 8;

/// One row of the window: the sums of Eq. (8)'s numerator and Eq. (9)'s normaliser over `values` (the row's
/// luminances) with `fx` (their spatial weights), around the centre `i_s`, `inv = 1 / (2 sigma_g²)`. Eq. (10) as
/// `exp(-q)`, the pairs past [`MAX_RANGE_EXPONENT`] weighted 0; without a branch, in [`LANES`] partial sums, so that
/// it vectorises.
#[inline]
fn row_sums(values: &[f32], fx: &[f32], i_s: f32, inv: f32) -> (f32, f32) {
    let pair = |i_p: f32, wx: f32| {
        let d = i_p - i_s;
        let q = d * d * inv;
        // A mask, not a branch: a branch around the exponential keeps the loop scalar (4x slower).
        let range = fastmath::exp(-q) * f32::from(u8::from(q <= MAX_RANGE_EXPONENT));
        let weight = wx * range;
        (weight * i_p, weight)
    };
    let (mut sum, mut k) = ([0.0f32; LANES], [0.0f32; LANES]);
    let (vs, ws) = (values.chunks_exact(LANES), fx.chunks_exact(LANES));
    let (v_tail, w_tail) = (vs.remainder(), ws.remainder());
    for (v, wx) in vs.zip(ws) {
        for l in 0..LANES {
            let (a, b) = pair(v[l], wx[l]);
            sum[l] += a;
            k[l] += b;
        }
    }
    let (mut s, mut n) = (sum.iter().sum::<f32>(), k.iter().sum::<f32>());
    for (&v, &wx) in v_tail.iter().zip(w_tail) {
        let (a, b) = pair(v, wx);
        s += a;
        n += b;
    }
    (s, n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn textured(w: usize, h: usize) -> Plane {
        Plane::new(w, h, (0..w * h).map(|i| 1.0 + ((i * 7919) % 101) as f32).collect()).unwrap()
    }

    #[test]
    fn the_stoppable_filter_never_stopped_is_the_exact_one() {
        let (plane, kernel) = (textured(40, 30), BilateralKernel { sigma_s: 3.0, sigma_g_relative: 0.15 });
        let never = || false;
        let a = Stoppable { stop: &never }.filter(&plane, &kernel);
        assert_eq!(a.values(), Exact.filter(&plane, &kernel).values());
    }

    #[test]
    fn a_stopped_filter_leaves_the_rows_after_the_stop_as_they_were() {
        // Stop after 5 rows were asked about: at most the rows begun by then are filtered (two threads may each
        // have begun one), every other row keeps its luminance.
        let (plane, kernel) = (textured(40, 30), BilateralKernel { sigma_s: 3.0, sigma_g_relative: 0.15 });
        let asked = AtomicUsize::new(0);
        let stop = || asked.fetch_add(1, Ordering::SeqCst) >= 5;
        let out = Stoppable { stop: &stop }.filter(&plane, &kernel);
        let kept = (0..30).filter(|&y| out.values()[y * 40..(y + 1) * 40] == plane.values()[y * 40..(y + 1) * 40]);
        assert!(kept.count() >= 25, "rows filtered after the stop");
        assert_eq!(asked.load(Ordering::SeqCst), 30, "asked once a row");
    }
}
