//! The time course of adaptation (Ledda et al. 2004, section 5, Eq. 14-17, Table 1; docs/time.md).
//!
//! After a change of illumination the half-saturation `sigma` of each pixel moves from `sigma_in` (the state before)
//! to `sigma_fin` (fully adapted to the new scene) as `sigma_t = sigma_fin + f(t) (sigma_in - sigma_fin)`, where
//! `f(t)`, the fraction of the way still to go, falls from 1 to 0. Two time courses share that structure:
//!
//! - [`TimeCourse::Paper`]: Eq. 14-15 exactly as printed. Dark: `f = (e^(K/t) - e^(K/tau)) / (e^K - e^(K/tau))`,
//!   cones with `tau_cone = 600 s`, rods the same on `t - tau_cone` with `tau_rod = 2400 s` (they have not begun
//!   before `tau_cone + 1`). Light: `f = 1 - ln t / ln rho`. `K = 12 - 0.0006 E` (Eq. 17) with `E = I t_pre`
//!   (Eq. 16) capped at 10567 cd/m²·s.
//! - [`TimeCourse::Fitted`]: the interpolation made in `log sigma`, with curve shapes fitted to the psychophysics the
//!   paper compares with (see [`fitted_fraction`]): the printed curves recover the cones within about a minute and
//!   the rods within about 5 minutes after the 10-minute break, far faster than the Hecht, Haig and Chase (1937) rod
//!   branch (about 0.2 log10 units a minute, 30-40 minutes in all).

use crate::fastmath;

/// `e^x` for the time courses, evaluated once per pixel and frame: [`fastmath::exp`] in f32 (within 2e-7 relative;
/// below `e^-87` it gives `e^-87`, where every curve is 0 to far better than that).
#[inline]
fn exp(x: f64) -> f64 {
    f64::from(fastmath::exp(x as f32))
}

/// `ln x` for the time courses, [`fastmath::ln`] in f32 (`x` > 0).
#[inline]
fn ln(x: f64) -> f64 {
    f64::from(fastmath::ln(x as f32))
}

/// `tau_cone` of Table 1, s: the length of the cones' dark-adaptation curve.
pub const TAU_CONE: f64 = 600.0;

/// `tau_rod` of Table 1, s: the length of the rods' dark-adaptation curve, which starts at `tau_cone`.
pub const TAU_ROD: f64 = 2400.0;

/// `rho_cone` of Table 1, s: the length of the cones' light-adaptation curve.
pub const RHO_CONE: f64 = 20.0;

/// `rho_rod`, s: missing from our copy of Table 1. Baker (1949), the light-adaptation data the paper cites (its
/// Fig. 8), shows thresholds falling fast in the first seconds and "complete equilibrium ... after around three
/// minutes": 180 s.
pub const RHO_ROD: f64 = 180.0;

/// The cap on the pre-adaptation energy `E` of Eq. (16), cd/m²·s (Mote and Riopelle 1953, 3320 mL·s).
pub const MAX_ENERGY: f64 = 10567.0;

/// Which photoreceptor system a curve is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum System {
    /// Cones.
    Cone,
    /// Rods.
    Rod,
}

/// Dark adaptation (the light went down) or light adaptation (it went up).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// `sigma_fin < sigma_in`: Eq. (14).
    Dark,
    /// `sigma_fin > sigma_in`: Eq. (15).
    Light,
}

/// Which time course to follow (docs/time.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeCourse {
    /// Eq. (14)-(17) as printed.
    #[default]
    Paper,
    /// Log-sigma interpolation with curves fitted to the psychophysics ([`fitted_fraction`]).
    Fitted,
}

/// Ledda et al. 2004, Eq. (17): `K = 12 - 0.0006 E`, with `E` (Eq. 16, cd/m²·s) capped at [`MAX_ENERGY`].
#[inline]
pub fn k_from_energy(energy: f64) -> f64 {
    12.0 - 0.0006 * energy.clamp(0.0, MAX_ENERGY)
}

/// Eq. (14) normalised by Table 1: the share of the way still to go after `t` seconds of a dark-adaptation curve of
/// length `tau`, `(e^(K/t) - e^(K/tau)) / (e^K - e^(K/tau))`; 1 before `t = 1 s`, 0 after `tau`.
#[inline]
fn paper_dark(t: f64, tau: f64, k: f64) -> f64 {
    if t <= 1.0 {
        return 1.0;
    }
    if t >= tau {
        return 0.0;
    }
    let end = exp(k / tau);
    (exp(k / t) - end) / (exp(k) - end)
}

/// Eq. (15) normalised by Table 1: `1 - ln t / ln rho`; 1 before 1 s, 0 after `rho` (`K` cancels).
#[inline]
fn paper_light(t: f64, rho: f64) -> f64 {
    if t <= 1.0 {
        1.0
    } else if t >= rho {
        0.0
    } else {
        1.0 - ln(t) / rho.ln()
    }
}

/// The printed time course: `f(t)` of Eq. (14)/(15) for `system`, `t` seconds after the change, with pre-adaptation
/// energy `energy` (cd/m²·s). Rods in the dark follow the cones' curve shape on `t - tau_cone`.
#[inline]
pub fn paper_fraction(system: System, direction: Direction, t: f64, energy: f64) -> f64 {
    let k = k_from_energy(energy);
    match (direction, system) {
        (Direction::Dark, System::Cone) => paper_dark(t, TAU_CONE, k),
        (Direction::Dark, System::Rod) => paper_dark(t - TAU_CONE, TAU_ROD, k),
        (Direction::Light, System::Cone) => paper_light(t, RHO_CONE),
        (Direction::Light, System::Rod) => paper_light(t, RHO_ROD),
    }
}

/// Parameters of the fitted time course, chosen so that the paper's validation experiment
/// (`crate::validation`) reproduces the psychophysics the paper compares with:
///
/// - Dark, cones: `f = exp(-t / tau_c)`, `tau_c` from 30 s (weak pre-adaptation) to 100 s (E at its cap): the cone
///   threshold falls within the first minutes and reaches its plateau by 7-10 min (Hecht, Haig and Chase 1937,
///   the paper's Fig. 7).
/// - Dark, rods: nothing until a short delay `t_d` (none after weak, 1 min after strong pre-adaptation); then
///   `log10 sigma` falls at a constant [`Fitted::ROD_RATE`] (the straight rod branch of Hecht, Haig and Chase 1937,
///   about 0.2 log10 units a minute) and eases into `sigma_fin` over [`Fitted::ROD_EASE`] log10 units (a softplus).
///   Rods recover from the start, hidden behind the cones until their threshold drops below the cone plateau: after
///   a strong bleach that takes about 8 minutes (the rod-cone break at 7-12 min), after weak light less, or the
///   break is absent (Haig 1941, the paper's Fig. 7). Unlike an exponential, a constant rate keeps the branch's slope
///   whatever the size of the change; the absolute threshold is reached after about 25-30 min.
/// - Light, cones: `f = 0.75 exp(-t / 2 s) + 0.25 exp(-t / 30 s)`, rods `0.5 exp(-t / 4 s) + 0.5 exp(-t / 40 s)`:
///   most of the change within seconds, complete after about 3 minutes (Baker 1949, the paper's Fig. 8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fitted;

impl Fitted {
    /// Cone dark time constant, s, at no pre-adaptation energy and at the cap.
    pub const CONE_TAU: (f64, f64) = (30.0, 100.0);
    /// Rod delay before the rod branch, s, at no pre-adaptation energy and at the cap.
    pub const ROD_DELAY: (f64, f64) = (0.0, 60.0);
    /// Rate of the rod branch, log10 units of `sigma` per second (0.2 a minute).
    pub const ROD_RATE: f64 = 0.2 / 60.0;
    /// Width of the easing into `sigma_fin` at the end of the rod branch, log10 units.
    pub const ROD_EASE: f64 = 0.1;
}

/// Strength of the pre-adaptation, 0 (none) to 1 (`E` at its cap): `(12 - K) / (12 - K_min)`.
#[inline]
fn strength(energy: f64) -> f64 {
    energy.clamp(0.0, MAX_ENERGY) / MAX_ENERGY
}

/// The fitted time course: `f(t)` as a fraction of the distance in `log sigma` still to go (see [`Fitted`]);
/// `log_ratio` is that distance at the start, `|log10(sigma_in / sigma_fin)|` (the rod branch runs at a fixed rate).
#[inline]
pub fn fitted_fraction(system: System, direction: Direction, t: f64, energy: f64, log_ratio: f64) -> f64 {
    let t = t.max(0.0);
    let s = strength(energy);
    let lerp = |(a, b): (f64, f64)| a + (b - a) * s;
    match (direction, system) {
        (Direction::Dark, System::Cone) => exp(-t / lerp(Fitted::CONE_TAU)),
        (Direction::Dark, System::Rod) => {
            let delay = lerp(Fitted::ROD_DELAY);
            if t <= delay || log_ratio <= 0.0 {
                return 1.0;
            }
            // The share of the log distance still to go: softplus(d0 - rate (t - delay)) over its value at the delay.
            let e = Fitted::ROD_EASE;
            let soft = |d: f64| e * ln(1.0 + exp(d / e)).max(d / e);
            (soft(log_ratio - Fitted::ROD_RATE * (t - delay)) / soft(log_ratio)).clamp(0.0, 1.0)
        }
        (Direction::Light, System::Cone) => 0.75 * exp(-t / 2.0) + 0.25 * exp(-t / 30.0),
        (Direction::Light, System::Rod) => 0.5 * exp(-t / 4.0) + 0.5 * exp(-t / 40.0),
    }
}

impl TimeCourse {
    /// `f(t)` of this time course; `log_ratio = |log10(sigma_in / sigma_fin)|` (used by the fitted rods only).
    #[inline]
    pub fn fraction(self, system: System, direction: Direction, t: f64, energy: f64, log_ratio: f64) -> f64 {
        match self {
            Self::Paper => paper_fraction(system, direction, t, energy),
            Self::Fitted => fitted_fraction(system, direction, t, energy, log_ratio),
        }
    }

    /// `sigma_t` between `sigma_in` and `sigma_fin` with `f` still to go: linear in sigma for the paper (Eq. 14,
    /// 15), linear in `log sigma` for the fitted course; `ln_ratio` is [`crate::fastmath::ln`] of
    /// `sigma_in / sigma_fin` (the caller has it from the course's distance), so the fitted course's power
    /// `(sigma_in / sigma_fin)^f` is [`crate::fastmath::powf`]'s without a second logarithm.
    #[inline]
    pub fn interpolate(self, sigma_in: f32, sigma_fin: f32, ln_ratio: f32, f: f64) -> f32 {
        match self {
            Self::Paper => (f64::from(sigma_fin) + f * (f64::from(sigma_in) - f64::from(sigma_fin))) as f32,
            // The ends exactly: `exp(f ln_ratio)` comes within `fastmath`'s bounds of them, not onto them.
            Self::Fitted if f >= 1.0 => sigma_in,
            Self::Fitted if f <= 0.0 => sigma_fin,
            Self::Fitted => {
                debug_assert_eq!(ln_ratio, crate::fastmath::ln(sigma_in / sigma_fin), "ln_ratio of these sigmas");
                sigma_fin * crate::fastmath::exp(f as f32 * ln_ratio)
            }
        }
    }

    /// Seconds after which the course is taken as ended (`sigma_t = sigma_fin`): `f` is below 10^-6 there for
    /// every energy, for a change of up to `log_ratio` log10 units (the tests check 4).
    #[inline]
    pub fn length(self, log_ratio: f64) -> f64 {
        match self {
            Self::Paper => TAU_CONE + TAU_ROD,
            Self::Fitted => Fitted::ROD_DELAY.1 + (log_ratio + 14.0 * Fitted::ROD_EASE) / Fitted::ROD_RATE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_and_energy_by_hand() {
        assert_eq!(k_from_energy(0.0), 12.0);
        // 12 - 0.0006 * 5000 = 9.
        assert!((k_from_energy(5000.0) - 9.0).abs() < 1e-12);
        // Capped at 10567: 12 - 6.3402 = 5.6598, whatever E above it.
        assert!((k_from_energy(10567.0) - 5.6598).abs() < 1e-9);
        assert_eq!(k_from_energy(1e9), k_from_energy(10567.0));
    }

    #[test]
    fn paper_dark_by_hand() {
        // K = 9 (E = 5000), cones, t = 2 s: (e^4.5 - e^0.015) / (e^9 - e^0.015) = (90.0171 - 1.0151) / (8103.08 - 1.0151)
        // = 0.010985.
        let f = paper_fraction(System::Cone, Direction::Dark, 2.0, 5000.0);
        assert!((f - 0.010_985).abs() < 1e-5, "{f}");
        assert_eq!(paper_fraction(System::Cone, Direction::Dark, 0.5, 5000.0), 1.0);
        assert_eq!(paper_fraction(System::Cone, Direction::Dark, 600.0, 5000.0), 0.0);
        // Rods have not begun before tau_cone + 1 s, then follow the same shape on t - 600.
        assert_eq!(paper_fraction(System::Rod, Direction::Dark, 300.0, 5000.0), 1.0);
        assert_eq!(paper_fraction(System::Rod, Direction::Dark, 601.0, 5000.0), 1.0);
        let r = paper_fraction(System::Rod, Direction::Dark, 602.0, 5000.0);
        // (e^4.5 - e^(9/2400)) / (e^9 - e^(9/2400)) = (90.0171 - 1.003757) / (8103.08 - 1.003757) = 0.010987.
        assert!((r - 0.010_987).abs() < 1e-5, "{r}");
        assert_eq!(paper_fraction(System::Rod, Direction::Dark, 3000.0, 5000.0), 0.0);
    }

    #[test]
    fn paper_light_by_hand() {
        // 1 - ln 10 / ln 20 = 1 - 2.302585 / 2.995732 = 0.231378.
        let f = paper_fraction(System::Cone, Direction::Light, 10.0, 0.0);
        assert!((f - 0.231_378).abs() < 1e-6);
        // Rods: 1 - ln 10 / ln 180 = 1 - 2.302585 / 5.192957 = 0.556594.
        let r = paper_fraction(System::Rod, Direction::Light, 10.0, 0.0);
        assert!((r - 0.556_594).abs() < 1e-6);
        assert_eq!(paper_fraction(System::Cone, Direction::Light, 25.0, 0.0), 0.0);
        assert_eq!(paper_fraction(System::Rod, Direction::Light, 0.9, 0.0), 1.0);
    }

    #[test]
    fn every_fraction_falls_from_one_to_zero() {
        for course in [TimeCourse::Paper, TimeCourse::Fitted] {
            for system in [System::Cone, System::Rod] {
                for direction in [Direction::Dark, Direction::Light] {
                    for energy in [0.0, 500.0, 1e5] {
                        let mut last = 1.0;
                        for i in 0..=4500 {
                            let f = course.fraction(system, direction, i as f64, energy, 4.0);
                            assert!(
                                (0.0..=1.0).contains(&f) && f <= last + 1e-12,
                                "{course:?} {system:?} {direction:?}"
                            );
                            last = f;
                        }
                        assert_eq!(course.fraction(system, direction, 0.0, energy, 4.0), 1.0);
                        assert!(course.fraction(system, direction, course.length(4.0), energy, 4.0) < 1e-6);
                    }
                }
            }
        }
    }

    #[test]
    fn interpolation_by_hand() {
        let ln100 = fastmath::ln(100.0);
        assert_eq!(TimeCourse::Paper.interpolate(100.0, 1.0, ln100, 0.5), 50.5);
        assert!((TimeCourse::Fitted.interpolate(100.0, 1.0, ln100, 0.5) - 10.0).abs() < 1e-5);
        assert_eq!(TimeCourse::Fitted.interpolate(100.0, 1.0, ln100, 0.0), 1.0);
        assert_eq!(TimeCourse::Paper.interpolate(100.0, 1.0, ln100, 1.0), 100.0);
    }

    #[test]
    fn fitted_rods_wait_for_the_break_longer_after_strong_light() {
        let weak = fitted_fraction(System::Rod, Direction::Dark, 30.0, 100.0, 4.0);
        let strong = fitted_fraction(System::Rod, Direction::Dark, 30.0, MAX_ENERGY, 4.0);
        assert!(weak < 1.0 && strong == 1.0);
    }

    #[test]
    fn fitted_rod_branch_runs_at_its_rate() {
        // Strong bleach, 4 log10 units to go: delay 60 s, then 0.2 log10/min. At 60 + 600 s, 2 units remain.
        let f = fitted_fraction(System::Rod, Direction::Dark, 660.0, MAX_ENERGY, 4.0);
        assert!((f * 4.0 - 2.0).abs() < 0.01, "{}", f * 4.0);
        let slope = (fitted_fraction(System::Rod, Direction::Dark, 400.0, MAX_ENERGY, 4.0)
            - fitted_fraction(System::Rod, Direction::Dark, 460.0, MAX_ENERGY, 4.0))
            * 4.0;
        assert!((slope - 0.2).abs() < 0.005, "log10 units per minute: {slope}");
        // Done (within 0.01 log10) by 40 min.
        assert!(fitted_fraction(System::Rod, Direction::Dark, 2400.0, MAX_ENERGY, 4.0) * 4.0 < 0.01);
    }
}
