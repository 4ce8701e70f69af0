//! Local adaptation strategies: how the bilateral filter of Eq. (8)-(10) is executed.
//!
//! The model asks for `I_A = bilateral(Y)` through [`AdaptationFilter`]; [`Exact`] computes Eq. (8)-(10) by brute
//! force (the reference), [`BilateralGrid`] approximates it in O(N) on a grid over `ln Y`. The GPU path
//! (`eyeadapt-gpu`) executes the same grid: it lays it out and decides by [`BilateralGrid::plan`].

mod exact;
mod grid;

pub use exact::{Exact, Stoppable, MAX_RANGE_EXPONENT};
pub use grid::{grid_ln, BilateralGrid, GridLayout, GridPlan, MIN_SLICE_WEIGHT};

use crate::frame::Plane;

/// The kernel of the bilateral filter, Eq. (8)-(10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BilateralKernel {
    /// Standard deviation of the spatial Gaussian `f`, in pixels. The paper gives none (docs/model.md §3).
    pub sigma_s: f32,
    /// Relative width of the range Gaussian `g`: `sigma_g = sigma_g_relative * I_s` (Eq. 10 and the text after it:
    /// 0.15).
    pub sigma_g_relative: f32,
}

impl BilateralKernel {
    /// Ledda et al. 2004, Eq. (10) with `sigma_g = 0.15 I_s`: the range weight of a pixel of luminance `i_p` for
    /// the centre `i_s`.
    #[inline]
    pub fn range_weight(&self, i_p: f32, i_s: f32) -> f32 {
        let sigma_g = self.sigma_g_relative * i_s;
        let d = i_p - i_s;
        (-(d * d) / (2.0 * sigma_g * sigma_g)).exp()
    }

    /// Eq. (10) written on `d = ln(i_p / i_s)`: `exp(-(e^d - 1)^2 / (2 * 0.15^2))`. It depends on `d` alone, which
    /// is what lets a grid over `ln I` use the printed kernel unchanged (not a Gaussian in `ln I`).
    #[inline]
    pub fn range_weight_log(&self, d: f32) -> f32 {
        let r = d.exp_m1();
        (-(r * r) / (2.0 * self.sigma_g_relative * self.sigma_g_relative)).exp()
    }

    /// The spatial Gaussian `f` of Eq. (8) at a squared distance of `d2` pixels².
    #[inline]
    pub fn spatial_weight(&self, d2: f32) -> f32 {
        (-d2 / (2.0 * self.sigma_s * self.sigma_s)).exp()
    }

    /// Radius of the spatial window in pixels: the Gaussian is cut at 3 `sigma_s`.
    pub fn spatial_radius(&self) -> usize {
        (3.0 * self.sigma_s).ceil().max(0.0) as usize
    }
}

/// A way of computing the local adaptation luminance `I_A` (Eq. 8-10).
pub trait AdaptationFilter: Sync {
    /// A short name for messages ("exact", "grid").
    fn name(&self) -> &'static str;

    /// The bilateral filter of `luminance` (every value finite and > 0, cd/m²) with `kernel`.
    fn filter(&self, luminance: &Plane, kernel: &BilateralKernel) -> Plane;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_form_of_the_range_kernel_equals_the_printed_one() {
        let k = BilateralKernel { sigma_s: 3.0, sigma_g_relative: 0.15 };
        for &(p, s) in &[(1.0f32, 1.0f32), (1.15, 1.0), (0.85, 1.0), (30.0, 10.0), (2e-3, 4e-3)] {
            let a = k.range_weight(p, s);
            let b = k.range_weight_log((p / s).ln());
            assert!((a - b).abs() < 1e-5, "{p} {s}: {a} {b}");
        }
        // By hand: I_p = 1.15 I_s is one sigma_g away: e^-0.5 = 0.606531.
        assert!((k.range_weight(1.15, 1.0) - 0.606_531).abs() < 1e-5);
    }
}
