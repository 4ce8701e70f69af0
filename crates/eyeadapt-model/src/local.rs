//! Local adaptation: the adaptation luminance `I_A(x, y)` of cones and rods from the bilateral filter
//! (Ledda et al. 2004, section 4.2, Eq. 8-10; docs/model.md §3).

use crate::calibration::MAX_SCENE_LUMINANCE;
use crate::colour;
use crate::filter::{AdaptationFilter, BilateralKernel};
use crate::frame::{Frame, Plane};
use crate::schedule;
use crate::ModelError;

/// `sigma_g / I_s` of Eq. (10): "good results with a wide range of input images for sigma_g = 0.15 * I_s".
pub const SIGMA_G_RELATIVE: f32 = 0.15;

/// Narrowest `sigma_g / I_s` accepted: 0.1%, finer than half floats (0.05%) and RGBE (0.4%) resolve luminance.
/// Narrower kernels broke the filters (fuzz/cli: at `--sigma-g 1e-45` the grid's count of range cells overflowed;
/// below about 5e-6 that count alone exceeds the grid's cell budget and its coarsening loop never ends; below about
/// 1e-17 `sigma_g²` underflows and the exact filter's centre weight is 0 × inf = NaN).
pub const MIN_SIGMA_G_RELATIVE: f32 = 1e-3;

/// Default spatial sigma as a fraction of the larger image side: 0.02 (Durand and Dorsey 2002's choice for the same
/// filter; the paper gives none, docs/model.md §3).
pub const SIGMA_S_RELATIVE: f32 = 0.02;

/// Luminances below this (cd/m²) are raised to it before filtering: the relative range kernel of Eq. (10) needs
/// `I > 0`, and 10^-6 cd/m² is the bottom of human vision (paper, section 1). It never reaches the output colour.
pub const LUMINANCE_FLOOR: f32 = 1e-6;

/// Narrowest spatial sigma used, px. At 0.1 px the nearest neighbour weighs e^-50 (2e-22) against the centre's 1, so
/// any narrower Gaussian is the same filter in f32; much narrower ones broke it (fuzz/cli: at `--sigma-s-px 1e-43`
/// `sigma_s²` underflows to 0, the exact filter's centre weight became 0/0 = NaN and the grid's cell count overflowed).
pub const MIN_SIGMA_S_PX: f32 = 0.1;

/// Width of the spatial Gaussian of Eq. (8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpatialSigma {
    /// A fraction of the larger image side.
    Relative(f32),
    /// Pixels.
    Pixels(f32),
}

impl Default for SpatialSigma {
    fn default() -> Self {
        Self::Relative(SIGMA_S_RELATIVE)
    }
}

impl SpatialSigma {
    /// The sigma in pixels for an image of `width` × `height`, at least [`MIN_SIGMA_S_PX`].
    pub fn pixels(&self, width: usize, height: usize) -> f32 {
        let px = match *self {
            Self::Relative(f) => f * width.max(height) as f32,
            Self::Pixels(p) => p,
        };
        px.max(MIN_SIGMA_S_PX)
    }

    /// Check the value.
    pub fn validate(&self) -> Result<(), ModelError> {
        let v = match *self {
            Self::Relative(v) | Self::Pixels(v) => v,
        };
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(ModelError::invalid("sigma_s", v, "must be > 0"))
        }
    }
}

/// Photopic `Y` (Eq. 6) and scotopic `Y'` (Eq. 7) of a scene frame, raised to [`LUMINANCE_FLOOR`] and lowered to
/// [`MAX_SCENE_LUMINANCE`] (NaN becomes the floor), so the filters always see finite, positive values.
#[allow(clippy::manual_clamp)] // max/min turn NaN into the floor, which clamp would keep
pub fn luminance_planes(scene: &Frame) -> (Plane, Plane) {
    let bound = |y: f32| y.max(LUMINANCE_FLOOR).min(MAX_SCENE_LUMINANCE);
    let (w, h) = (scene.width(), scene.height());
    let (mut photopic, mut scotopic) = (vec![0.0f32; w * h], vec![0.0f32; w * h]);
    let pixels = scene.pixels();
    schedule::for_each_row_pair(&mut photopic, &mut scotopic, w, move |y, p, s| {
        for ((p, s), &rgb) in p.iter_mut().zip(s.iter_mut()).zip(&pixels[y * w..]) {
            (*p, *s) = (bound(colour::photopic(rgb)), bound(colour::scotopic(rgb)));
        }
    });
    let plane = |v| Plane::new(w, h, v).expect("frame size");
    (plane(photopic), plane(scotopic))
}

/// The adaptation luminance of cones and rods, cd/m².
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptationMaps {
    /// `I_A` of the cones: the bilateral filter of `Y`.
    pub cone: Plane,
    /// `I_A` of the rods: the bilateral filter of `Y'`.
    pub rod: Plane,
}

/// Ledda et al. 2004, section 4.2: `I_A` for cones and rods, the bilateral filter (Eq. 8-10) "applied both to
/// scotopic and photopic luminances".
pub fn adaptation_maps(
    photopic: &Plane,
    scotopic: &Plane,
    kernel: &BilateralKernel,
    filter: &dyn AdaptationFilter,
) -> AdaptationMaps {
    AdaptationMaps { cone: filter.filter(photopic, kernel), rod: filter.filter(scotopic, kernel) }
}
