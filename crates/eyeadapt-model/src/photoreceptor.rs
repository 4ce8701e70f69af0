//! The photoreceptors: Naka-Rushton response of cones and rods and their half-saturation (Ledda et al. 2004,
//! section 4, Eq. 1-5).

/// Naka-Rushton exponent `n` of Eq. (1). The paper gives only `0.7 < n < 2.0`; 0.73 is the value of Pattanaik et
/// al. (2000), the model this one extends (docs/model.md §4).
pub const N: f32 = 0.73;

/// Exponent `alpha` of the half-saturation, Eq. (4): 0.69 (Xie and Stockham 1989, as the paper gives it).
pub const ALPHA: f32 = 0.69;

/// Scale `beta` of the cones' half-saturation, Eq. (4), in cd/m²: the paper gives "a value between 5.83 and 2.0
/// depending on the receptor" (after Eq. 5); the cones take 2.0 and the rods 5.83, the assignment under which a
/// scene seen by rods shows darker than one seen by cones, as the paper's night figures imply (docs/model.md §4).
pub const BETA_CONE: f32 = 2.0;

/// Scale `beta` of the rods' half-saturation, Eq. (4), in cd/m² (see [`BETA_CONE`]).
pub const BETA_ROD: f32 = 5.83;

/// The constants of one photoreceptor system: `sigma = beta * I_A^alpha` (Eq. 4, 5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Receptor {
    /// Exponent `alpha` of Eq. (4).
    pub alpha: f32,
    /// Scale `beta` of Eq. (4), cd/m².
    pub beta: f32,
}

impl Receptor {
    /// The cones of the paper (Eq. 2, 4).
    pub const CONE: Self = Self { alpha: ALPHA, beta: BETA_CONE };
    /// The rods of the paper (Eq. 3, 4).
    pub const ROD: Self = Self { alpha: ALPHA, beta: BETA_ROD };
    /// The cones of the other reading of the paper's betas, 5.83 for cones and 2.0 for rods: the printed chain of
    /// `--display paper` (docs/model.md §4).
    pub const CONE_PRINTED: Self = Self { alpha: ALPHA, beta: BETA_ROD };
    /// The rods of that reading (see [`Receptor::CONE_PRINTED`]).
    pub const ROD_PRINTED: Self = Self { alpha: ALPHA, beta: BETA_CONE };

    /// Ledda et al. 2004, Eq. (4)/(5): half-saturation `sigma = I_A^alpha * beta` from the adaptation luminance
    /// `i_a` (cd/m²).
    #[inline]
    pub fn half_saturation(&self, i_a: f32) -> f32 {
        i_a.powf(self.alpha) * self.beta
    }

    /// Eq. (4) from the natural log of `I_A`: `beta * exp(alpha ln I_A)`, for callers that have `ln I_A` already.
    #[inline]
    pub fn half_saturation_ln(&self, ln_i_a: f32) -> f32 {
        crate::fastmath::exp(self.alpha * ln_i_a) * self.beta
    }

    /// The inverse of Eq. (4): the adaptation luminance (cd/m²) whose half-saturation is `sigma`.
    #[inline]
    pub fn adaptation_luminance(&self, sigma: f32) -> f32 {
        (sigma / self.beta).powf(1.0 / self.alpha)
    }
}

/// Ledda et al. 2004, Eq. (1)-(3): the response `R = Y^n / (Y^n + sigma^n)` to luminance `y` at half-saturation
/// `sigma`, in [0, 1].
#[inline]
pub fn response(y: f32, sigma: f32, n: f32) -> f32 {
    let yn = y.powf(n);
    yn / (yn + sigma.powf(n))
}

/// Ledda et al. 2004, Eq. (12)/(13) without the mesopic weight: the luminance that gives response `r` at
/// half-saturation `sigma_disp`, `sigma_disp * (R / (1 - R))^(1/n)`. Infinite at `r = 1`.
#[inline]
pub fn inverse_response(r: f32, sigma_disp: f32, n: f32) -> f32 {
    sigma_disp * (r / (1.0 - r)).powf(1.0 / n)
}

/// The closed form of `inverse_response(response(y, sigma, n), sigma_disp, n)`: `sigma_disp * y / sigma`.
///
/// Eq. (1) and its inverse (12, 13) use the same `n`, so the round trip is exact in real arithmetic and this form
/// avoids `1 - R` rounding to 0 at highlights (docs/model.md §4). The operator uses it; a test checks the two agree.
#[inline]
pub fn relayed_luminance(y: f32, sigma: f32, sigma_disp: f32) -> f32 {
    sigma_disp * y / sigma
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn response_by_hand() {
        assert!((response(7.0, 7.0, N) - 0.5).abs() < 1e-6, "R(sigma) = 1/2 by definition");
        // 2^0.73 = 1.658639; 1.658639 / 2.658639 = 0.623868.
        assert!((response(2.0, 1.0, N) - 0.623_868).abs() < 1e-5);
        assert_eq!(response(0.0, 1.0, N), 0.0);
    }

    #[test]
    fn half_saturation_by_hand() {
        // 100^0.69 = 10^1.38 = 23.98833; * 5.83 = 139.852 cd/m² (the rods'; the printed chain's cones).
        assert!((Receptor::ROD.half_saturation(100.0) - 139.852).abs() < 1e-2);
        assert!((Receptor::CONE_PRINTED.half_saturation(100.0) - 139.852).abs() < 1e-2);
        // 1^0.69 * 2.0 = 2.0 cd/m².
        assert_eq!(Receptor::CONE.half_saturation(1.0), 2.0);
        // Display, Eq. 12 text: 40^0.69 * 5.83 = 74.3173 cd/m².
        assert!((Receptor::CONE_PRINTED.half_saturation(40.0) - 74.3173).abs() < 1e-2);
        for i_a in [1e-5f32, 0.37, 40.0, 3e4] {
            let (a, b) = (Receptor::CONE.half_saturation(i_a), Receptor::CONE.half_saturation_ln(i_a.ln()));
            assert!((a / b - 1.0).abs() < 1e-5, "{i_a}: {a} vs {b}");
        }
        let back = Receptor::ROD.adaptation_luminance(Receptor::ROD.half_saturation(0.37));
        assert!((back - 0.37).abs() < 1e-5);
    }

    #[test]
    fn closed_form_matches_the_printed_inverse() {
        for &(y, sigma) in &[(0.01, 3.0), (1.0, 1.0), (50.0, 12.0), (800.0, 60.0), (1e-4, 0.02)] {
            let printed = inverse_response(response(y, sigma, N), 74.3, N);
            let closed = relayed_luminance(y, sigma, 74.3);
            assert!((printed - closed).abs() <= 1e-3 * closed, "{y} {sigma}: {printed} vs {closed}");
        }
    }

    #[test]
    fn response_rises_with_luminance() {
        let mut last = 0.0;
        for k in -60..60 {
            let r = response(10f32.powf(k as f32 / 10.0), 5.0, N);
            assert!(r >= last);
            last = r;
        }
    }
}
