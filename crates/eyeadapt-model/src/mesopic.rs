//! The mesopic factor: how much of a pixel's output the cones carry (Ledda et al. 2004, section 4.3, Eq. 11).

/// log10 of the adaptation luminance (cd/m²) below which the cones carry nothing: 0.01 cd/m² (Eq. 11's `+2`).
pub const LOG_SCOTOPIC_LIMIT: f32 = -2.0;

/// Width in log10 units of the mesopic transition: 2.6, up to about 4 cd/m², where rods saturate (Eq. 11).
pub const LOG_MESOPIC_WIDTH: f32 = 2.6;

/// Ledda et al. 2004, Eq. (11): `mes = 3x^2 - 2x^3` with `x = (log10 I_A + 2) / 2.6`, clamped to [0, 1]
/// (docs/model.md §5). `i_a` is the cones' adaptation luminance in cd/m²; 1 is all cones, 0 all rods.
#[inline]
pub fn mesopic_factor(i_a: f32) -> f32 {
    mesopic_factor_log10(i_a.log10())
}

/// Eq. (11) from `log10 I_A`, for callers that have the logarithm already.
#[inline]
#[allow(clippy::manual_clamp)] // max/min turn NaN into 0 without a branch, which clamp would keep
pub fn mesopic_factor_log10(log10_i_a: f32) -> f32 {
    let x = ((log10_i_a - LOG_SCOTOPIC_LIMIT) / LOG_MESOPIC_WIDTH).max(0.0).min(1.0);
    x * x * (3.0 - 2.0 * x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesopic_factor_by_hand() {
        assert_eq!(mesopic_factor(0.01), 0.0);
        assert_eq!(mesopic_factor(1e-5), 0.0);
        assert!((mesopic_factor(10f32.powf(0.6)) - 1.0).abs() < 1e-5);
        assert_eq!(mesopic_factor(1e4), 1.0);
        // x = 0.5 at log10 I_A = -0.7: 3/4 - 2/8 = 0.5.
        assert!((mesopic_factor(10f32.powf(-0.7)) - 0.5).abs() < 1e-5);
        // x = 0.25 at log10 I_A = -1.35: 3/16 - 2/64 = 0.15625.
        assert!((mesopic_factor(10f32.powf(-1.35)) - 0.15625).abs() < 1e-5);
        assert_eq!(mesopic_factor(0.0), 0.0);
    }
}
