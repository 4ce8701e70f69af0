//! Fast `ln`, `exp` and `powf` for the per-pixel passes, written without branches or libm calls so that loops over
//! pixels vectorise.
//!
//! Errors (measured against the standard library in the tests below, over the ranges the model uses):
//! - [`ln`]: within `2.4e-7 + 1.2e-7 |ln x|` for every normal positive `x`, about one unit in the last place of the
//!   result (measured: 9.8e-7 at most for `x` in `[1e-7, 1e7]`). `x = 2^e m`, `m` in `[sqrt(1/2), sqrt(2))`,
//!   `ln m = 2 atanh t`, `t = (m - 1) / (m + 1)`, series to `t^9` (truncation below 1e-9).
//! - [`exp`]: within 2e-7 relative for `x` in `[-87, 88]` (measured: 9.9e-8). `2^n e^g`, `|g| <= ln 2 / 2`, Taylor
//!   series to `g^7` (truncation below 2e-8); the argument is clamped to that range, so it never returns infinity,
//!   zero or a subnormal.
//! - [`powf`]: `exp(p ln x)`, relative error within `|p| (2.4e-7 + 1.2e-7 |ln x|) + |p ln x| 1.2e-7 + 2e-7`.
//!
//! All three are pure functions of their arguments: the same input gives the same output on every thread.

const LOG2_E: f32 = std::f32::consts::LOG2_E;
const LN_2_HI: f32 = 0.693_145_75;
const LN_2_LO: f32 = 1.428_606_8e-6;

/// Natural logarithm of a positive, finite, normal `x` (others: unspecified but finite, never a panic).
#[inline]
pub fn ln(x: f32) -> f32 {
    let bits = x.to_bits();
    // Split x = 2^e · m with m in [sqrt(1/2), sqrt(2)): subtracting the bits of sqrt(1/2) moves the exponent cut.
    let offset = bits.wrapping_sub(0x3f35_04f3);
    let e = (offset as i32) >> 23;
    let m = f32::from_bits(bits.wrapping_sub((e as u32) << 23));
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series = 1.0 + t2 * (1.0 / 3.0 + t2 * (1.0 / 5.0 + t2 * (1.0 / 7.0 + t2 * (1.0 / 9.0))));
    let e = e as f32;
    e * LN_2_HI + (2.0 * t * series + e * LN_2_LO)
}

/// `e^x`, with `x` clamped to `[-87, 88]` (the normal range of f32).
#[inline]
pub fn exp(x: f32) -> f32 {
    let x = x.clamp(-87.0, 88.0);
    // Round to nearest without a libm call: adding 1.5 · 2^23 leaves the integer part in the low mantissa bits.
    const ROUND: f32 = 12_582_912.0;
    let n = (x * LOG2_E + ROUND) - ROUND;
    // g = x - n ln 2 in two steps (Cody and Waite): LN_2_HI has few bits, so n · LN_2_HI is exact.
    let g = (x - n * LN_2_HI) - n * LN_2_LO;
    let p = 1.0
        + g * (1.0
            + g * (1.0 / 2.0
                + g * (1.0 / 6.0 + g * (1.0 / 24.0 + g * (1.0 / 120.0 + g * (1.0 / 720.0 + g * (1.0 / 5040.0)))))));
    let scale = f32::from_bits(((n as i32 + 127) as u32) << 23);
    p * scale
}

/// `x^p` for positive, finite `x`: `exp(p ln x)`.
#[inline]
pub fn powf(x: f32, p: f32) -> f32 {
    exp(p * ln(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `step`-th f32 bit pattern from `lo` to `hi` (positive floats are ordered like their bits).
    fn sweep(lo: f32, hi: f32, step: u32) -> impl Iterator<Item = f32> {
        (lo.to_bits()..=hi.to_bits()).step_by(step as usize).map(f32::from_bits)
    }

    #[test]
    fn ln_error_is_within_its_bound() {
        let worst = sweep(f32::MIN_POSITIVE, f32::MAX, 97)
            .map(|x| {
                let exact = f64::from(x).ln();
                (f64::from(ln(x)) - exact).abs() / (2.4e-7 + 1.2e-7 * exact.abs())
            })
            .fold(0.0, f64::max);
        assert!(worst <= 1.0, "ln: error {worst} of its bound");
        assert_eq!(ln(1.0), 0.0);
    }

    #[test]
    fn exp_error_is_within_its_bound() {
        let worst = (-870_000..=880_000)
            .map(|k| k as f32 * 1e-4)
            .map(|x| (f64::from(exp(x)) / f64::from(x).exp() - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 2e-7, "exp: max rel error {worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(1e4).is_finite() && exp(-1e4) > 0.0, "clamped, never inf or 0");
    }

    #[test]
    fn powf_error_is_within_its_bound() {
        // The model's powers: 1/2.4 (sRGB), alpha = 0.69, the shoulder's -1.5, on display and scene values.
        for p in [1.0 / 2.4, 0.69, -1.5, 2.4] {
            let worst = sweep(1e-6, 1e6, 9_973)
                .map(|x| {
                    let exact = f64::from(x).powf(f64::from(p));
                    let (pa, l) = (f64::from(p).abs(), f64::from(x).ln().abs());
                    let bound = pa * (2.4e-7 + 1.2e-7 * l) + pa * l * 1.2e-7 + 2e-7;
                    (f64::from(powf(x, p)) / exact - 1.0).abs() / bound
                })
                .fold(0.0, f64::max);
            assert!(worst <= 1.0, "powf(x, {p}): error {worst} of its bound");
        }
    }
}
