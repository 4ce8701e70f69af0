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
//! - [`TimeCourse::Fitted`]: the interpolation made in `log sigma`, with the curve shapes of the psychophysics the
//!   paper compares with (see [`Fitted`]): the printed curves recover the cones within seconds and the rods almost
//!   in a step after the 10-minute break, where the eye recovers its cones exponentially with a time constant of
//!   1-2 minutes and its rods in two linear phases of log threshold, S2 (0.24 log10 units a minute) and the slower
//!   S3, reaching the absolute threshold after 30-40 minutes (Lamb and Pugh 2004; Hecht, Haig and Chase 1937).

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

/// The least share of the way still to go that [`TimeCourse::origin`] divides by.
pub const MIN_FRACTION: f64 = 1e-6;

/// The farthest a course's start lies from its end, as `|ln(sigma_in / sigma_fin)|` (17 decades).
pub const MAX_LN_RATIO: f64 = 40.0;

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

impl Direction {
    /// The direction of a course from `sigma_from` to `sigma_to`: dark if it falls, light otherwise.
    #[inline]
    pub fn between(sigma_from: f32, sigma_to: f32) -> Self {
        if sigma_to < sigma_from {
            Self::Dark
        } else {
            Self::Light
        }
    }
}

/// Which time course to follow (docs/time.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum TimeCourse {
    /// Eq. (14)-(17) as printed.
    #[default]
    Paper,
    /// Log-sigma interpolation with curves fitted to the psychophysics ([`fitted_fraction`]).
    Fitted,
}

/// `K` of Eq. (17) without pre-adaptation energy: 12.
pub const K_MAX: f64 = 12.0;

/// The fall of `K` per unit of pre-adaptation energy, Eq. (17): 0.0006 per cd/m²·s.
pub const K_PER_ENERGY: f64 = 0.0006;

/// Ledda et al. 2004, Eq. (17): `K = 12 - 0.0006 E`, with `E` (Eq. 16, cd/m²·s) capped at [`MAX_ENERGY`].
#[inline]
pub fn k_from_energy(energy: f64) -> f64 {
    K_MAX - K_PER_ENERGY * energy.clamp(0.0, MAX_ENERGY)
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

/// Parameters of the fitted time course (docs/time.md (The two time courses)). With `s = E / MAX_ENERGY` (0 to 1)
/// the strength of the pre-adaptation (Eq. 16, the paper's handle on it), a pair `(a, b)` is the value at `s = 0`
/// and at `s = 1`, linear between. The TVI experiment's full-strength white (`crate::validation::tvi`) reproduces
/// each phase's literature value: the test `fitted_phases_lie_in_the_literature_ranges` measures them.
///
/// - Dark, cones: `f = exp(-t / tau_c)` in `log sigma`.
/// - Dark, rods: `log10 sigma` stays at `sigma_in` for a delay, then falls at S2 for [`Fitted::ROD_S2_LENGTH`],
///   then at S3, and eases into `sigma_fin` over [`Fitted::ROD_EASE`] (a softplus). The phases are set by the time
///   since the change and by `E`, not by `sigma_fin`: after a bleach the rods' threshold is raised as by an
///   "equivalent background" that decays with time since the bleach, whatever the light after it (reviewed by
///   Lamb and Pugh 2004), and the course ends where that falls below the new scene's own level. The
///   rods recover from the end of the delay, hidden behind the cones until their threshold falls below the cone
///   plateau: the rod-cone break, later after stronger and brighter pre-adaptation (a higher `sigma_in`, a longer
///   delay) and earlier or absent after weak light (Haig 1941; Hecht, Haig and Chase 1937; the paper's Fig. 7).
/// - Light: `f` a sum of two exponentials in `log sigma`, [`Fitted::CONE_LIGHT`] and [`Fitted::ROD_LIGHT`]: most
///   of the change within seconds, complete after about 3 minutes (Baker 1949, the paper's Fig. 8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fitted;

impl Fitted {
    /// Cone dark time constant, s: after a full bleach the cone threshold recovers exponentially with a time
    /// constant of 1-2 min (Lamb and Pugh 2004), after weak light within a minute or so (the paper's Fig. 7). A
    /// target seen against its own adaptation (`sigma_fin ∝ I^0.69`, Eq. 4) has a threshold whose tail stands above
    /// that of `sigma`, so its curve's fitted constant is a little longer than this one.
    pub const CONE_TAU: (f64, f64) = (30.0, 80.0);
    /// Delay of the rods' recovery, s: none after weak light; after a full bleach long enough that S2, from the
    /// TVI white's `sigma_in`, crosses the cone plateau at 9-10 min, inside the break's 7-12 min after a strong
    /// bleach (Lamb and Pugh 2004; Hecht, Haig and Chase 1937).
    pub const ROD_DELAY: (f64, f64) = (0.0, 140.0);
    /// S2, log10 units of `sigma` a second: 0.24 a minute, the rate of rhodopsin regeneration, the same whatever
    /// the bleach (Lamb and Pugh 2004: "S2 ≈ 0.24 log units/min").
    pub const ROD_S2: f64 = 0.24 / 60.0;
    /// How long S2 lasts after the delay, s: S3 then begins about 18 min after a full bleach, the knee that lets
    /// the rods, falling at S2 from the break at 9-10 min and then at S3, reach the absolute threshold after 30-40
    /// min (Lamb and Pugh 2004), about 3.2 log10 units below the cone plateau in the TVI experiment (3.6 in Pugh
    /// 1975's data as Lamb and Pugh show them).
    pub const ROD_S2_LENGTH: f64 = 930.0;
    /// S3, log10 units of `sigma` a second: 0.07 a minute, markedly slower than S2, near a third of it, as the
    /// absolute threshold is approached (Lamb and Pugh 2004: 0.06-0.08).
    pub const ROD_S3: f64 = 0.07 / 60.0;
    /// Width of the easing into `sigma_fin` at the end of the rod branch, log10 units: narrow, so that the branch
    /// keeps its slopes to within a few tenths of a log unit of the end.
    pub const ROD_EASE: f64 = 0.1;
    /// Cone light adaptation, `(weight, time constant s)` of two exponentials: Baker's (1949) thresholds fall
    /// "very rapidly within the first few seconds" after the field's onset and reach "complete equilibrium ...
    /// after around three minutes" (the paper's Fig. 8), so 95% of the way in `log sigma` goes with a time constant
    /// of 1 s and the rest with one of 45 s (`e^-4` of it left at 3 min). The share left is a brightness
    /// overshoot of the display, `(sigma_fin / sigma_t)`: a slow share larger than a few percent keeps a bright
    /// field over the display's peak, nothing on it visible, for tens of seconds (`validation::light`).
    pub const CONE_LIGHT: [(f64, f64); 2] = [(0.95, 1.0), (0.05, 45.0)];
    /// Rod light adaptation, likewise, a little slower than the cones' (the paper's `rho_rod` exceeds
    /// `rho_cone`): 90% with a time constant of 2 s, the rest with one of 45 s, complete after about three
    /// minutes, as Baker (1949) describes ([`RHO_ROD`]).
    pub const ROD_LIGHT: [(f64, f64); 2] = [(0.9, 2.0), (0.1, 45.0)];
    /// The rod branch is taken as ended this many [`Fitted::ROD_EASE`] widths past `sigma_fin`:
    /// softplus(-15 e) / softplus(0) < 10^-6.
    pub const END_EASES: f64 = 15.0;
    /// The shortest length of a fitted course, s: the cones' `e^(-t / tau)` is below 10^-6 past 13.9 `tau` (14 of
    /// the longest), and the light course's slowest term, the rods' 0.1 `e^(-t / 45 s)`, past 518 s (530).
    pub const MIN_LENGTH: f64 = f64::max(14.0 * Fitted::CONE_TAU.1, 530.0);
}

/// Strength of the pre-adaptation, 0 (none) to 1 (`E` at its cap): `(12 - K) / (12 - K_min)`.
#[inline]
fn strength(energy: f64) -> f64 {
    energy.clamp(0.0, MAX_ENERGY) / MAX_ENERGY
}

/// `a + (b - a) s`.
#[inline]
fn lerp((a, b): (f64, f64), s: f64) -> f64 {
    a + (b - a) * s
}

/// The fitted rods' fall of `log10 sigma` in the dark, `t` s after the change, at pre-adaptation strength `s`
/// (0 to 1): none during the delay, then S2 for [`Fitted::ROD_S2_LENGTH`], then S3.
#[inline]
fn rod_fall(t: f64, s: f64) -> f64 {
    let t = t - lerp(Fitted::ROD_DELAY, s);
    if t <= 0.0 {
        0.0
    } else {
        Fitted::ROD_S2 * t.min(Fitted::ROD_S2_LENGTH) + Fitted::ROD_S3 * (t - Fitted::ROD_S2_LENGTH).max(0.0)
    }
}

/// The time at which [`rod_fall`] reaches `fall` (log10 units) at full strength, the latest of every strength: the
/// strength only delays the same fall.
#[inline]
fn rod_time_to_fall(fall: f64) -> f64 {
    let s2 = Fitted::ROD_S2 * Fitted::ROD_S2_LENGTH;
    Fitted::ROD_DELAY.1
        + if fall <= s2 { fall / Fitted::ROD_S2 } else { Fitted::ROD_S2_LENGTH + (fall - s2) / Fitted::ROD_S3 }
}

/// The rods' easing into `sigma_fin`: `e ln(1 + e^(d / e))` with `e` = [`Fitted::ROD_EASE`], `d` log10 units above
/// it (the rods' `log10 sigma` before the easing).
#[inline]
fn rod_ease(d: f64) -> f64 {
    let (e, x) = (Fitted::ROD_EASE, d / Fitted::ROD_EASE);
    // Past 20 widths `ln(1 + e^x)` is `x` to 2e-9.
    if x > 20.0 {
        d
    } else {
        e * ln(1.0 + exp(x))
    }
}

/// The derivative of [`rod_ease`]: the logistic function of `d / e`.
#[inline]
fn rod_ease_slope(d: f64) -> f64 {
    1.0 / (1.0 + exp(-d / Fitted::ROD_EASE))
}

/// The inverse of [`rod_ease`]: `d + e ln(1 - e^(-d / e))` for `d > 0`.
#[inline]
fn rod_unease(d: f64) -> f64 {
    let x = d / Fitted::ROD_EASE;
    if x > 20.0 {
        d
    } else {
        // Bounded below where `1 - e^-x` rounds to 0: the caller raises the result to `d` there.
        d + Fitted::ROD_EASE * ln((1.0 - exp(-x)).max(1e-30))
    }
}

/// The distance `L` (log10 units) at the start of a fitted rod course in the dark that, after a fall of `fall`,
/// still has `left` to go: `L ease(L - fall) / ease(L) = left` ([`fitted_fraction`] times `L`). Exact where `L`
/// is large against the easing (`ease(L) = L`), else by Newton's method from there. The left side rises with `L`
/// and is at most `L`, so `L >= left`.
fn rod_distance(left: f64, fall: f64) -> f64 {
    if fall <= 0.0 || left <= 0.0 {
        return left.max(0.0);
    }
    // With `ease(L) = L` (past 20 widths) the equation is `ease(L - fall) = left`, solved exactly.
    let mut l = fall + rod_unease(left);
    if l / Fitted::ROD_EASE > 20.0 {
        return l;
    }
    l = l.max(left);
    for _ in 0..12 {
        let (ease_l, ease_d) = (rod_ease(l), rod_ease(l - fall));
        let h = l * ease_d / ease_l;
        let slope =
            ease_d / ease_l + l * (rod_ease_slope(l - fall) * ease_l - ease_d * rod_ease_slope(l)) / (ease_l * ease_l);
        let next = (l - (h - left) / slope).max(left);
        let done = (next - l).abs() <= 1e-7 * l;
        l = next;
        if done {
            break;
        }
    }
    l
}

/// The time after the end of the delay at which [`rod_fall`] reaches `fall` (log10 units).
#[inline]
fn rod_time_to_fall_at_full(fall: f64) -> f64 {
    rod_time_to_fall(fall) - Fitted::ROD_DELAY.1
}

/// The fitted time course: `f(t)` as a fraction of the distance in `log sigma` still to go (see [`Fitted`]);
/// `log_ratio` is that distance at the start, `|log10(sigma_in / sigma_fin)|` (the rod branch runs at fixed rates).
#[inline]
pub fn fitted_fraction(system: System, direction: Direction, t: f64, energy: f64, log_ratio: f64) -> f64 {
    let t = t.max(0.0);
    let s = strength(energy);
    match (direction, system) {
        (Direction::Dark, System::Cone) => exp(-t / lerp(Fitted::CONE_TAU, s)),
        (Direction::Dark, System::Rod) => {
            let fall = rod_fall(t, s);
            if fall <= 0.0 || log_ratio <= 0.0 {
                return 1.0;
            }
            // The share of the log distance still to go: softplus(d0 - fall) over its value at the start.
            (rod_ease(log_ratio - fall) / rod_ease(log_ratio)).clamp(0.0, 1.0)
        }
        (Direction::Light, System::Cone) => Fitted::CONE_LIGHT.iter().map(|&(w, tau)| w * exp(-t / tau)).sum(),
        (Direction::Light, System::Rod) => Fitted::ROD_LIGHT.iter().map(|&(w, tau)| w * exp(-t / tau)).sum(),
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

    /// The latest time, up to `t`, at which a course towards `sigma_fin` can stand at `sigma_now` from a start
    /// [`TimeCourse::origin`] can give: within [`MAX_LN_RATIO`] of `sigma_fin` for the fitted course (`f` at least
    /// `|ln(sigma_now / sigma_fin)| / MAX_LN_RATIO`), and above 0 for the paper's light course, linear in sigma
    /// (`sigma_t >= sigma_fin (1 - f)`, so `f` at least `1 - sigma_now / sigma_fin`). The paper's dark course and
    /// the fitted rods in the dark reach any `sigma_now` at any time. `f_t` is the course's `f(t)`.
    pub fn latest_clock(self, system: System, t: f64, energy: f64, f_t: f64, sigma_now: f32, sigma_fin: f32) -> f64 {
        let direction = Direction::between(sigma_now, sigma_fin);
        let (now, fin) = (f64::from(sigma_now), f64::from(sigma_fin));
        let least = match (self, direction, system) {
            (Self::Paper, Direction::Dark, _) | (Self::Fitted, Direction::Dark, System::Rod) => return t,
            (Self::Paper, Direction::Light, _) => 1.0 - now / fin,
            (Self::Fitted, _, _) => (now / fin).ln().abs() / MAX_LN_RATIO,
        };
        if f_t >= least {
            return t;
        }
        self.time_at_fraction(system, direction, energy, least).min(t)
    }

    /// Whether the curve runs on the rods' fall rather than on `f`: the fitted rods in the dark, whose `f` depends
    /// on the distance ([`fitted_fraction`]).
    #[inline]
    pub fn runs_on_fall(self, system: System, direction: Direction) -> bool {
        (self, direction, system) == (Self::Fitted, Direction::Dark, System::Rod)
    }

    /// How far along its curve a course is after `t` seconds, from 0 (its start) to 2 (its end), rising with `t`:
    /// over the curve's first, flat part (`f = 1`: the paper's first second, the printed rods' wait for `tau_cone +
    /// 1 s`, the fitted rods' delay) the share of it gone, `t / t_flat`, 0 to 1; after it `2 - f` (the fitted rods
    /// in the dark, whose `f` depends on the distance: `1 + fall / (1 + fall)` of their fall in log10 units). A
    /// clock set back in progress, not in seconds, moves a course's `f` in proportion, not onto a steep second
    /// ([`crate::adapter::set_back`]). `f_t`, the curve's `f(t)` where the caller has it, spares evaluating it.
    pub fn progress(self, system: System, direction: Direction, t: f64, energy: f64, f_t: Option<f64>) -> f64 {
        let flat = self.flat(system, direction, energy);
        if t <= flat {
            return if flat > 0.0 { t.max(0.0) / flat } else { 1.0 };
        }
        if self.runs_on_fall(system, direction) {
            let fall = rod_fall(t, strength(energy));
            return 1.0 + fall / (1.0 + fall);
        }
        2.0 - f_t.unwrap_or_else(|| self.fraction(system, direction, t, energy, 0.0))
    }

    /// The time at which a course is `progress` along its curve ([`TimeCourse::progress`] inverted).
    pub fn clock_at(self, system: System, direction: Direction, progress: f64, energy: f64) -> f64 {
        let flat = self.flat(system, direction, energy);
        if progress <= 1.0 {
            return progress.max(0.0) * flat;
        }
        if self.runs_on_fall(system, direction) {
            let share = (progress - 1.0).min(1.0 - 1e-6);
            return lerp(Fitted::ROD_DELAY, strength(energy)) + rod_time_to_fall_at_full(share / (1.0 - share));
        }
        let f = (2.0 - progress).clamp(0.0, 1.0);
        if f <= 0.0 {
            return self.length(0.0);
        }
        self.time_at_fraction(system, direction, energy, f).max(flat)
    }

    /// The length of the flat first part of a curve, s: where `f = 1`; past it [`TimeCourse::progress`] is `2 - f`
    /// (but for the fitted rods in the dark).
    pub fn flat(self, system: System, direction: Direction, energy: f64) -> f64 {
        match (self, direction, system) {
            (Self::Paper, Direction::Dark, System::Rod) => TAU_CONE + 1.0,
            (Self::Paper, _, _) => 1.0,
            (Self::Fitted, Direction::Dark, System::Rod) => lerp(Fitted::ROD_DELAY, strength(energy)),
            (Self::Fitted, _, _) => 0.0,
        }
    }

    /// The time at which this course's curve has `least` (0 to 1) still to go: Eq. (14) and (15) and the fitted
    /// cones' exponential solved for `t`; the fitted light curves, sums of two exponentials, by bisection (the
    /// fitted rods' dark curve depends on the distance: not here).
    fn time_at_fraction(self, system: System, direction: Direction, energy: f64, least: f64) -> f64 {
        match (self, direction) {
            (Self::Paper, Direction::Dark) => {
                // (e^(K/t) - e^(K/tau)) / (e^K - e^(K/tau)) = least, on t - tau_cone for the rods.
                let k = k_from_energy(energy);
                let (tau, offset) = if system == System::Cone { (TAU_CONE, 0.0) } else { (TAU_ROD, TAU_CONE) };
                let end = exp(k / tau);
                offset + k / ln(least * (exp(k) - end) + end)
            }
            (Self::Paper, Direction::Light) => {
                let rho = if system == System::Cone { RHO_CONE } else { RHO_ROD };
                rho.powf(1.0 - least)
            }
            (Self::Fitted, Direction::Dark) => -lerp(Fitted::CONE_TAU, strength(energy)) * ln(least),
            (Self::Fitted, Direction::Light) => {
                // f falls from 1 at 0 to below 1e-6 by MIN_LENGTH: bisect for the last time it is at `least`.
                let f = |t: f64| fitted_fraction(system, direction, t, energy, 0.0);
                let (mut early, mut late) = (0.0, Fitted::MIN_LENGTH);
                for _ in 0..40 {
                    let mid = 0.5 * (early + late);
                    if f(mid) >= least {
                        early = mid;
                    } else {
                        late = mid;
                    }
                }
                early
            }
        }
    }

    /// The `sigma_in` of a course towards `sigma_fin` that stands at `sigma_now` `t` seconds after it began:
    /// [`TimeCourse::interpolate`] solved for its start, so that a course can take a new `sigma_fin` and keep its
    /// clock without `sigma_t` jumping (docs/time.md (The state kept per pixel)). The direction is that from
    /// `sigma_now` to `sigma_fin`; `f_t` is the course's `f(t)` (which for every curve but the fitted rods' in the
    /// dark does not depend on the distance; those are solved for from their fall). Where the course is all but
    /// over at `t` (`f` below [`MIN_FRACTION`]) the start is the one `f = MIN_FRACTION` would need, a jump towards
    /// `sigma_fin` that vanishes as `f` reaches it; the start is kept within [`MAX_LN_RATIO`] of `sigma_fin` and
    /// above 0.
    pub fn origin(self, system: System, t: f64, energy: f64, f_t: f64, sigma_now: f32, sigma_fin: f32) -> f32 {
        if sigma_now == sigma_fin {
            return sigma_fin;
        }
        let direction = Direction::between(sigma_now, sigma_fin);
        let on_fall = self.runs_on_fall(system, direction);
        let not_begun = if on_fall { rod_fall(t.max(0.0), strength(energy)) <= 0.0 } else { f_t >= 1.0 };
        if not_begun {
            return sigma_now; // the course starts where the eye is, exactly
        }
        let (now, fin) = (f64::from(sigma_now), f64::from(sigma_fin));
        let ln_in = match self {
            Self::Paper => {
                let f = f_t.max(MIN_FRACTION);
                return (fin + (now - fin) / f).max(fin * (-MAX_LN_RATIO).exp()) as f32;
            }
            Self::Fitted => {
                let ln_now = ln(now / fin);
                if on_fall {
                    let fall = rod_fall(t.max(0.0), strength(energy));
                    rod_distance(ln_now * std::f64::consts::LOG10_E, fall) * std::f64::consts::LN_10
                } else {
                    ln_now / f_t.max(MIN_FRACTION)
                }
            }
        };
        (fin * ln_in.clamp(-MAX_LN_RATIO, MAX_LN_RATIO).exp()) as f32
    }

    /// Seconds after which the course is taken as ended (`sigma_t = sigma_fin`): `f` is below 10^-6 there for
    /// every system, direction and energy, for a change of `log_ratio` log10 units.
    #[inline]
    pub fn length(self, log_ratio: f64) -> f64 {
        match self {
            Self::Paper => TAU_CONE + TAU_ROD,
            Self::Fitted => {
                rod_time_to_fall(log_ratio.max(0.0) + Fitted::END_EASES * Fitted::ROD_EASE).max(Fitted::MIN_LENGTH)
            }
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
    fn fitted_rods_fall_at_s2_then_s3() {
        // Strong bleach, 6 log10 units to go: 140 s of delay, S2 (0.24 log10/min) for 930 s, then S3 (0.07).
        let left = |t: f64| fitted_fraction(System::Rod, Direction::Dark, t, MAX_ENERGY, 6.0) * 6.0;
        let slope = |a: f64, b: f64| (left(a) - left(b)) / ((b - a) / 60.0);
        assert_eq!(left(140.0), 6.0, "nothing during the delay");
        assert!((slope(300.0, 1000.0) - 0.24).abs() < 1e-3, "S2: {} log10/min", slope(300.0, 1000.0));
        assert!((slope(1200.0, 2400.0) - 0.07).abs() < 1e-3, "S3: {} log10/min", slope(1200.0, 2400.0));
        // At the knee, 140 + 930 s, 0.24 * 15.5 = 3.72 log10 units have gone.
        assert!((6.0 - left(1070.0) - 3.72).abs() < 0.005, "{}", 6.0 - left(1070.0));
        // Weaker pre-adaptation: the same phases, earlier by the shorter delay.
        let weak = fitted_fraction(System::Rod, Direction::Dark, 1070.0 - 140.0, 0.0, 6.0) * 6.0;
        assert!((weak - left(1070.0)).abs() < 1e-4, "{weak}");
    }

    #[test]
    fn fitted_course_ends_within_its_length_for_small_and_large_changes() {
        for log_ratio in [0.02, 0.5, 4.0, 8.0] {
            let end = TimeCourse::Fitted.length(log_ratio);
            for system in [System::Cone, System::Rod] {
                for direction in [Direction::Dark, Direction::Light] {
                    for energy in [0.0, 2000.0, 5000.0, MAX_ENERGY] {
                        let f = fitted_fraction(system, direction, end, energy, log_ratio);
                        assert!(f < 1e-6, "{system:?} {direction:?} E {energy} ratio {log_ratio}: {f}");
                    }
                }
            }
        }
    }

    /// `sigma_t` of the course from `sigma_in` to `sigma_fin` after `t` seconds, as the adapter computes it.
    fn sigma_after(course: TimeCourse, system: System, t: f64, energy: f64, sigma_in: f32, sigma_fin: f32) -> f32 {
        let ln_ratio = crate::fastmath::ln(sigma_in / sigma_fin);
        let log_ratio = f64::from(ln_ratio.abs() * std::f32::consts::LOG10_E);
        let direction = Direction::between(sigma_in, sigma_fin);
        let f = course.fraction(system, direction, t, energy, log_ratio);
        course.interpolate(sigma_in, sigma_fin, ln_ratio, f)
    }

    #[test]
    fn a_course_from_its_origin_passes_through_the_point_it_was_solved_for() {
        // Both courses, both systems, both directions, early and late on the curves (the fitted rods before, in
        // and after their delay, at S2 and at S3), from a few percent to four decades still to go.
        for course in [TimeCourse::Paper, TimeCourse::Fitted] {
            for system in [System::Cone, System::Rod] {
                for t in [0.5, 1.05, 3.0, 30.0, 130.0, 400.0, 700.0, 1500.0] {
                    for energy in [0.0, 3000.0, MAX_ENERGY] {
                        for ratio in [1.03f32, 3.0, 1e4, 1.0 / 1.03, 1.0 / 3.0, 1e-4] {
                            let fin = 0.8f32;
                            let now = fin * ratio;
                            let direction = if ratio > 1.0 { Direction::Dark } else { Direction::Light };
                            let f = |t| course.fraction(system, direction, t, energy, 0.0);
                            let t = course.latest_clock(system, t, energy, f(t), now, fin);
                            let start = course.origin(system, t, energy, f(t), now, fin);
                            let back = sigma_after(course, system, t, energy, start, fin);
                            let what = format!("{course:?} {system:?} t {t} E {energy} ratio {ratio}");
                            assert!(start.is_finite() && start > 0.0, "{what}: start {start}");
                            let beyond = if ratio > 1.0 { start >= now } else { start <= now };
                            assert!(beyond, "{what}: the start {start} lies beyond sigma_now");
                            // Where the curve is all but over the start is bounded (MIN_FRACTION), sigma_t nearer
                            // the end: only there may it come back short of `now`.
                            if f(t) > 1e-4 {
                                assert!((back / now - 1.0).abs() < 2e-5, "{what}: {back} instead of {now}");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_fitted_rods_distance_solves_its_equation() {
        // L ease(L - fall) / ease(L) = left, with the fall and the distance left from tiny to large against the
        // easing's 0.1 log10 units.
        for fall in [1e-4, 0.03, 0.1, 0.5, 2.0, 4.0] {
            for left in [1e-5, 0.01, 0.1, 0.3, 1.0, 3.0, 6.0] {
                let l = rod_distance(left, fall);
                let back = l * rod_ease(l - fall) / rod_ease(l);
                assert!(l >= left, "fall {fall} left {left}: L {l}");
                // Within f32's resolution of the easing, `ln(1 + e^x)` for small `e^x`.
                assert!((back - left).abs() < 1e-4 * left + 1e-8, "fall {fall} left {left}: L {l} gives {back}");
            }
        }
    }

    #[test]
    fn the_time_at_a_fraction_inverts_the_curve() {
        for course in [TimeCourse::Paper, TimeCourse::Fitted] {
            for system in [System::Cone, System::Rod] {
                for direction in [Direction::Dark, Direction::Light] {
                    if (course, system, direction) == (TimeCourse::Fitted, System::Rod, Direction::Dark) {
                        continue; // depends on the distance, never asked
                    }
                    for energy in [0.0, 5000.0, MAX_ENERGY] {
                        for least in [0.5, 0.1, 1e-3] {
                            let t = course.time_at_fraction(system, direction, energy, least);
                            let f = course.fraction(system, direction, t, energy, 0.0);
                            let what = format!("{course:?} {system:?} {direction:?} E {energy}: f({t}) = {f}");
                            assert!((f / least - 1.0).abs() < 1e-4, "{what}, not {least}");
                        }
                    }
                }
            }
        }
    }
}
