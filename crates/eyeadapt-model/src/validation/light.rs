//! The paper's light-adaptation data as an experiment (Ledda et al. 2004, section 5, Fig. 8, after Baker 1949): the
//! eye adapted to the dark, a uniform field steps up to one of several levels, and the increment threshold on it
//! (the smallest increment of a central target that is seen) is found at each time after the step. Baker's
//! thresholds are highest at the onset of the field and fall fast in the first seconds, by about 0.5 log10 units in
//! all, to an equilibrium reached after about three minutes.
//!
//! At each time the threshold is found afresh (a frame at `t` depends on `t` alone, [`crate::adapter`]): unlike
//! dark adaptation's, it need not fall all the time. Increments are tried on a grid of Weber fractions
//! ([`Light::increments`], 0.1 log10 apart), and between the largest unseen and the smallest seen by bisection to
//! 1/32 of a step. The criterion for *seen* is the module's ([`super`]).

use crate::adapter::{Adapter, PreAdaptation};
use crate::filter::AdaptationFilter;
use crate::temporal::TimeCourse;
use crate::{Frame, ModelError, StaticOperator};

use super::{displayed_difference, target_scene};

/// The experiment's set-up.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Luminance adapted to before the step (the dark), cd/m².
    pub dark: f32,
    /// How long the dark was seen, s.
    pub dark_duration: f64,
    /// Field luminances after the step, cd/m².
    pub levels: Vec<f32>,
    /// Weber fractions `ΔL / L` tried, log-spaced, increasing.
    pub increments: Vec<f32>,
    /// How long each field is watched, s.
    pub duration: f64,
    /// Just-noticeable difference of displayed luminance, cd/m².
    pub jnd: f32,
    /// Side of the square test image and of its central target, pixels.
    pub size: (usize, usize),
}

/// Bisection steps between the largest unseen and the smallest seen increment of [`Light::increments`].
const BISECTIONS: usize = 5;

impl Light {
    /// The default experiment: 20 minutes at 10^-3 cd/m² (dark-adapted), then fields of 0.1, 1, 10 and 100 cd/m²
    /// (mesopic to photopic; Baker's foveal data are the cones') watched for 5 minutes, Weber fractions 10^-3 to
    /// 10, JND 1% of `L_da` (as the TVI experiment's).
    pub fn standard(op: &StaticOperator) -> Self {
        Self {
            dark: 1e-3,
            dark_duration: 1200.0,
            levels: vec![0.1, 1.0, 10.0, 100.0],
            increments: (0..=40).map(|i| 10f32.powf(-3.0 + 0.1 * i as f32)).collect(),
            duration: 300.0,
            jnd: 0.01 * op.display.adaptation,
            size: (24, 8),
        }
    }

    /// The times at which the threshold is found: every 0.5 s for the first 10 s, every 2 s to a minute, then
    /// every 10 s.
    pub fn times(&self) -> Vec<f64> {
        let fast = (0..20).map(|i| f64::from(i) * 0.5);
        let middle = (5..30).map(|i| f64::from(i) * 2.0);
        let slow = (6..).map(|i| f64::from(i) * 10.0).take_while(|&t| t <= self.duration);
        fast.chain(middle).chain(slow).collect()
    }

    /// The test scene: the field at `level` with a central target `increment` cd/m² above it.
    pub fn scene(&self, level: f32, increment: f32) -> Frame {
        target_scene(self.size, level, level + increment)
    }
}

/// The increment threshold over time on one field.
#[derive(Clone, Debug, PartialEq)]
pub struct Thresholds {
    /// Field luminance, cd/m².
    pub level: f32,
    /// `(t s, log10 threshold increment cd/m²)`; `None` where no increment tried is seen.
    pub curve: Vec<(f64, Option<f64>)>,
}

/// Whether an increment on `level` is seen `t` s after the step.
fn seen(
    setup: &Light,
    op: &StaticOperator,
    filter: &dyn AdaptationFilter,
    course: TimeCourse,
    level: f32,
    increment: f32,
    t: f64,
) -> Result<bool, ModelError> {
    let mut adapter = Adapter::new(op.printed_chain(), filter, course)?;
    adapter.pre_adapt(PreAdaptation::Luminance(setup.dark), setup.dark_duration, 0.0)?;
    let shown = adapter.process(&setup.scene(level, increment), t)?;
    Ok(displayed_difference(&shown.display, op) >= setup.jnd)
}

/// log10 of the increment threshold on `level` `t` s after the step, cd/m²; `None` if no increment tried is seen.
pub fn threshold_at(
    setup: &Light,
    op: &StaticOperator,
    filter: &dyn AdaptationFilter,
    course: TimeCourse,
    level: f32,
    t: f64,
) -> Result<Option<f64>, ModelError> {
    let is_seen = |w: f32| seen(setup, op, filter, course, level, w * level, t);
    let mut smallest = None;
    for (i, &w) in setup.increments.iter().enumerate() {
        if is_seen(w)? {
            smallest = Some(i);
            break;
        }
    }
    let Some(i) = smallest else { return Ok(None) };
    // Bisect in log between the largest unseen and the smallest seen (none below the grid's first).
    let mut hi = setup.increments[i].ln();
    if i > 0 {
        let mut lo = setup.increments[i - 1].ln();
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if is_seen(mid.exp())? {
                hi = mid;
            } else {
                lo = mid;
            }
        }
    }
    Ok(Some(f64::from(hi.exp() * level).log10()))
}

/// Run the experiment on every field.
pub fn run(
    setup: &Light,
    op: &StaticOperator,
    filter: &dyn AdaptationFilter,
    course: TimeCourse,
) -> Result<Vec<Thresholds>, ModelError> {
    let times = setup.times();
    setup
        .levels
        .iter()
        .map(|&level| {
            let curve = times
                .iter()
                .map(|&t| Ok((t, threshold_at(setup, op, filter, course, level, t)?)))
                .collect::<Result<_, ModelError>>()?;
            Ok(Thresholds { level, curve })
        })
        .collect()
}

/// How the threshold on one field settles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recovery {
    /// Field luminance, cd/m².
    pub level: f32,
    /// First time an increment is seen, s (before it the display is saturated: the viewer is dazzled).
    pub first_seen_s: f64,
    /// log10 of the threshold then, cd/m².
    pub first: f64,
    /// log10 of the final threshold (at the end of the experiment), cd/m².
    pub final_threshold: f64,
    /// The time after which the threshold stays within 10% of its final value ([`WITHIN`]), s.
    pub t90_s: f64,
}

/// "Within 10% of the final threshold": `|log10(threshold / final)| <= log10(1 / 0.9)`.
pub const WITHIN: f64 = 0.045_757_49;

/// How the threshold of `curve` settles; `None` if no increment is ever seen.
pub fn recovery(thresholds: &Thresholds) -> Option<Recovery> {
    let curve = &thresholds.curve;
    let &(first_seen_s, first) = curve.iter().find_map(|(t, v)| v.map(|v| (*t, v))).as_ref()?;
    let final_threshold = curve.last()?.1?;
    let settled = |v: &Option<f64>| v.is_some_and(|v| (v - final_threshold).abs() <= WITHIN);
    let last_out = curve.iter().rposition(|(_, v)| !settled(v));
    let t90_s = last_out.map_or(curve[0].0, |i| curve[i + 1].0);
    Some(Recovery { level: thresholds.level, first_seen_s, first, final_threshold, t90_s })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::Exact;
    use crate::temporal::{RHO_CONE, RHO_ROD};

    #[test]
    fn recovery_by_hand() {
        let curve = vec![(0.0, None), (1.0, Some(1.0)), (2.0, Some(0.3)), (3.0, Some(0.03)), (4.0, Some(0.0))];
        let r = recovery(&Thresholds { level: 10.0, curve }).unwrap();
        assert_eq!((r.first_seen_s, r.first, r.final_threshold), (1.0, 1.0, 0.0));
        // 0.03 is within log10(1/0.9) = 0.046 of the final 0, 0.3 is not: settled from 3 s.
        assert_eq!(r.t90_s, 3.0);
        let never = Thresholds { level: 1.0, curve: vec![(0.0, None), (1.0, None)] };
        assert_eq!(recovery(&never), None);
    }

    #[test]
    fn the_threshold_found_is_the_smallest_increment_seen() {
        // Long after the step to 10 cd/m²: the threshold found is seen, 1% less (more than a bisection step) is not.
        let op = StaticOperator::default();
        let setup = Light::standard(&op);
        let t = 1000.0;
        let threshold = threshold_at(&setup, &op, &Exact, TimeCourse::Fitted, 10.0, t).unwrap().unwrap();
        let at = |log10: f64| seen(&setup, &op, &Exact, TimeCourse::Fitted, 10.0, 10f32.powf(log10 as f32), t).unwrap();
        assert!(at(threshold) && !at(threshold - 0.004), "10^{threshold}");
    }

    /// How the threshold settles on each of the standard experiment's fields under `course`.
    fn recoveries(course: TimeCourse) -> Vec<Recovery> {
        let op = StaticOperator::default();
        let setup = Light::standard(&op);
        let r: Vec<Recovery> = run(&setup, &op, &Exact, course).unwrap().iter().map(|t| recovery(t).unwrap()).collect();
        for (r, &level) in r.iter().zip(&setup.levels) {
            // The experiment's end is the fully adapted threshold: the course has ended by then.
            let adapted = threshold_at(&setup, &op, &Exact, course, level, 3600.0).unwrap().unwrap();
            assert!((r.final_threshold - adapted).abs() < 0.01, "{course:?}: {r:?}, adapted 10^{adapted}");
            eprintln!("{course:?}: {r:?}");
        }
        r
    }

    #[test]
    fn fitted_light_adaptation_is_mostly_done_in_seconds_and_complete_in_three_minutes() {
        // Baker 1949 (the paper's Fig. 8): thresholds measurable and falling fast within the first seconds after the
        // onset, equilibrium after about three minutes.
        for r in recoveries(TimeCourse::Fitted) {
            assert!(r.first_seen_s <= 10.0, "{} cd/m²: nothing seen for {} s", r.level, r.first_seen_s);
            assert!(r.t90_s <= 180.0, "{} cd/m²: within 10% of the final threshold after {} s", r.level, r.t90_s);
        }
    }

    #[test]
    fn paper_light_adaptation_is_that_of_the_printed_equations() {
        // Eq. 15 as printed: the cones' course ends at rho_cone = 20 s, the rods' at rho_rod = 180 s. On the
        // photopic fields (mes = 1 at 10 and 100 cd/m²) the threshold has settled by 20 s; on 1 cd/m², where the
        // rods are part of what is seen, it takes over a minute.
        let r = recoveries(TimeCourse::Paper);
        let at = |level: f32| r.iter().find(|r| r.level == level).unwrap();
        assert!(at(10.0).t90_s <= RHO_CONE && at(100.0).t90_s <= RHO_CONE, "{r:?}");
        assert!(at(1.0).t90_s > 60.0 && at(1.0).t90_s <= RHO_ROD, "{r:?}");
    }
}
