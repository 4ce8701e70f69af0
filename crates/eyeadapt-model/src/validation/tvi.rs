//! The paper's dark-adaptation experiment (Ledda et al. 2004, section 6.1, Fig. 10-11): a bright white
//! pre-adaptation, then scenes of a dim constant background with a central target of increasing luminance, each
//! watched for 40 minutes; the criterion for *seen* is the module's ([`super`]).

use crate::adapter::{Adapter, PreAdaptation};
use crate::filter::AdaptationFilter;
use crate::temporal::TimeCourse;
use crate::{Frame, ModelError, StaticOperator};

use super::{displayed_difference, target_scene};

/// The experiment's set-up.
#[derive(Clone, Debug, PartialEq)]
pub struct Tvi {
    /// Pre-adaptation luminance (white), cd/m².
    pub white: f32,
    /// How long the white was seen, s.
    pub white_duration: f64,
    /// Background luminance of the test scenes, cd/m².
    pub background: f32,
    /// Target luminances, cd/m² (at least 20, log-spaced, by default).
    pub targets: Vec<f32>,
    /// How long each scene is watched, s.
    pub duration: f64,
    /// Just-noticeable difference of displayed luminance, cd/m².
    pub jnd: f32,
    /// Side of the square test image and of its central target, pixels.
    pub size: (usize, usize),
}

impl Tvi {
    /// The default experiment: 1000 cd/m² white for 5 min (its energy is far above the cap of Eq. 16: a strong
    /// bleach), a 10^-5 cd/m² background (scotopic), 40 targets log-spaced from 1.2·10^-5 to 30 cd/m², 40 minutes
    /// each, JND 1% of `L_da`.
    pub fn standard(op: &StaticOperator) -> Self {
        let (lo, hi, n) = (1.2e-5f32.log10(), 30f32.log10(), 40);
        let targets = (0..n).map(|i| 10f32.powf(lo + (hi - lo) * i as f32 / (n - 1) as f32)).collect();
        Self {
            white: 1000.0,
            white_duration: 300.0,
            background: 1e-5,
            targets,
            duration: 2400.0,
            jnd: 0.01 * op.display.adaptation,
            size: (24, 8),
        }
    }

    /// The times at which the scene is looked at: every second for the first two minutes, then every 5 s.
    pub fn times(&self) -> Vec<f64> {
        let mut t: Vec<f64> = (0..120).map(f64::from).collect();
        let mut s = 120.0;
        while s <= self.duration {
            t.push(s);
            s += 5.0;
        }
        t
    }

    /// The test scene for one target: a uniform background with a central square target (grey, D65).
    pub fn scene(&self, target: f32) -> Frame {
        target_scene(self.size, self.background, target)
    }
}

/// When one target was first seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// Target luminance, cd/m².
    pub target: f32,
    /// Seconds after the white went off; `None` if not seen within the experiment.
    pub seen: Option<f64>,
}

/// Run the experiment for every target.
pub fn run(
    setup: &Tvi,
    op: &StaticOperator,
    filter: &dyn AdaptationFilter,
    course: TimeCourse,
) -> Result<Vec<Detection>, ModelError> {
    let times = setup.times();
    setup
        .targets
        .iter()
        .map(|&target| {
            let scene = setup.scene(target);
            let mut adapter = Adapter::new(op.printed_chain(), filter, course)?;
            adapter.pre_adapt(PreAdaptation::Luminance(setup.white), setup.white_duration, 0.0)?;
            for &t in &times {
                let shown = adapter.process(&scene, t)?;
                if displayed_difference(&shown.display, op) >= setup.jnd {
                    return Ok(Detection { target, seen: Some(t) });
                }
            }
            Ok(Detection { target, seen: None })
        })
        .collect()
}

/// The dimmest target seen by `t`, cd/m².
fn dimmest_seen(detections: &[Detection], t: f64) -> Option<f32> {
    let seen = detections.iter().filter(|d| d.seen.is_some_and(|s| s <= t)).map(|d| d.target);
    seen.fold(None, |m: Option<f32>, v| Some(m.map_or(v, |m| m.min(v))))
}

/// The threshold curve: for each time, log10 of the dimmest target seen by then (`None` before any is seen).
pub fn threshold_curve(detections: &[Detection], times: &[f64]) -> Vec<(f64, Option<f64>)> {
    times.iter().map(|&t| (t, dimmest_seen(detections, t).map(|v| f64::from(v).log10()))).collect()
}

/// The threshold curve as increments: for each time, log10 of the dimmest target seen by then less the
/// background, the test's luminance added to its field, which is what dark adaptometry reports. Near the end the
/// totals of [`threshold_curve`] bend toward the background (10^-5 cd/m² in the standard experiment), flattening
/// the last phase; the increments do not.
pub fn increment_curve(detections: &[Detection], times: &[f64], background: f32) -> Vec<(f64, Option<f64>)> {
    let above = |v: f32| (f64::from(v) - f64::from(background)).log10();
    times.iter().map(|&t| (t, dimmest_seen(detections, t).map(above))).collect()
}

/// The shape of the threshold curve: where the rod branch begins and how fast it falls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Branches {
    /// The rod-cone break, s: the first time after the cone plateau at which the threshold has fallen
    /// [`BREAK_DROP`] log10 units below the plateau.
    pub break_s: f64,
    /// log10 of the threshold on the cone plateau (where the curve is flattest between 2 and 20 minutes).
    pub plateau: f64,
    /// log10 of the final threshold (at the end of the experiment).
    pub final_threshold: f64,
    /// Mean fall of the rod branch, log10 units per minute: from the plateau at the break down to within 0.2 log10
    /// units of the final threshold (S2 and S3 together: [`super::phases`] tells them apart).
    pub rod_rate: f64,
    /// Latest time a target was first seen, s.
    pub last_seen_s: f64,
}

/// How far (log10 units) below the cone plateau the threshold must fall to mark the break: a little less than the
/// spacing of the standard targets (0.165 log10 units), so one more target seen is enough.
pub const BREAK_DROP: f64 = 0.15;

/// Find the two branches of the threshold curve. The plateau is where the curve falls slowest (least-squares slope
/// over 3-minute windows, sampled every 10 s) between 2 and 20 minutes; the break is the first time after it at
/// which the threshold is [`BREAK_DROP`] below the plateau. `None` if the curve never falls again after its plateau.
pub fn branches(detections: &[Detection], times: &[f64]) -> Option<Branches> {
    let curve: Vec<(f64, f64)> = threshold_curve(detections, times)
        .into_iter()
        .filter_map(|(t, v)| v.map(|v| (t, v)))
        .filter(|(t, _)| (*t as i64) % 10 == 0)
        .collect();
    let final_threshold = curve.last()?.1;
    // Fall rate (log10 per minute) by least squares over t ± 90 s.
    let rate = |t: f64| {
        let w: Vec<&(f64, f64)> = curve.iter().filter(|(s, _)| (s - t).abs() <= 90.0).collect();
        let n = w.len() as f64;
        let (mt, mv) = (w.iter().map(|p| p.0).sum::<f64>() / n, w.iter().map(|p| p.1).sum::<f64>() / n);
        let cov: f64 = w.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum();
        let var: f64 = w.iter().map(|p| (p.0 - mt).powi(2)).sum();
        -60.0 * cov / var
    };
    let window = curve.iter().filter(|(t, _)| (120.0..=1200.0).contains(t));
    let &(t_plateau, plateau) = window.min_by(|a, b| rate(a.0).total_cmp(&rate(b.0)))?;
    let &(break_s, _) = curve.iter().find(|(t, v)| *t > t_plateau && *v <= plateau - BREAK_DROP)?;
    let &(end, end_value) = curve.iter().find(|(t, v)| *t >= break_s && *v - final_threshold <= 0.2)?;
    let last_seen_s = detections.iter().filter_map(|d| d.seen).fold(0.0, f64::max);
    let rod_rate = if end > break_s { (plateau - end_value) / ((end - break_s) / 60.0) } else { f64::INFINITY };
    Some(Branches { break_s, plateau, final_threshold, rod_rate, last_seen_s })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::Exact;
    use crate::validation::phases::{fit_dark, Literature, Phases};

    #[test]
    fn tvi_falls_in_two_branches_with_the_break_at_7_to_12_minutes() {
        let op = StaticOperator::default();
        let setup = Tvi::standard(&op);
        assert!(setup.targets.len() >= 20);
        for course in [TimeCourse::Paper, TimeCourse::Fitted] {
            let d = run(&setup, &op, &Exact, course).unwrap();
            let curve = threshold_curve(&d, &setup.times());
            let first = curve.iter().find_map(|p| p.1).unwrap();
            let last = curve.last().unwrap().1.unwrap();
            assert!(first - last > 3.0, "{course:?}: the threshold falls by over 3 log10 units: {first} -> {last}");
            let b = branches(&d, &setup.times()).unwrap_or_else(|| panic!("{course:?}: two branches"));
            assert!((420.0..=720.0).contains(&b.break_s), "{course:?}: break at {} s", b.break_s);
            let cones = d.iter().filter(|x| x.seen.is_some_and(|s| s < b.break_s)).count();
            let rods = d.iter().filter(|x| x.seen.is_some_and(|s| s >= b.break_s)).count();
            assert!(cones >= 5 && rods >= 5, "{course:?}: {cones} targets before the break, {rods} after");
            assert!(b.plateau - b.final_threshold > 2.5, "{course:?}: rods reach far below the cone plateau");
            // The rod branch's slopes, S2 then S3, are those of `fitted_phases_lie_in_the_literature_ranges`: its
            // mean (`rod_rate`) mixes the two.
            if course == TimeCourse::Fitted {
                assert!(b.last_seen_s > 1800.0, "fitted: targets still first seen after 30 min ({} s)", b.last_seen_s);
            }
        }
    }

    /// The phases of the standard experiment's increment curve under `course`, after `white` cd/m² for
    /// `duration` s.
    fn phases_after(course: TimeCourse, white: f32, duration: f64) -> Option<Phases> {
        let op = StaticOperator::default();
        let setup = Tvi { white, white_duration: duration, ..Tvi::standard(&op) };
        let d = run(&setup, &op, &Exact, course).unwrap();
        let p = fit_dark(&increment_curve(&d, &setup.times(), setup.background));
        eprintln!("{course:?} after {white} cd/m² for {duration} s: {p:?}");
        p
    }

    #[test]
    fn fitted_phases_lie_in_the_literature_ranges() {
        // After a full bleach: cone time constant 1-2 min, rod-cone break at 7-12 min, S2 0.2-0.24 and S3
        // 0.06-0.08 log10 units a minute, absolute threshold after 30-40 min.
        let p = phases_after(TimeCourse::Fitted, 1000.0, 300.0).expect("cone, S2 and S3 phases");
        let within = |(a, b): (f64, f64), x: f64| (a..=b).contains(&x);
        assert!(within(Literature::CONE_TAU_S, p.cone_tau_s), "cone tau {} s", p.cone_tau_s);
        assert!(within(Literature::BREAK_S, p.break_s), "break at {} s", p.break_s);
        assert!(within(Literature::S2, p.s2), "S2 {} log10/min", p.s2);
        assert!(within(Literature::S3, p.s3), "S3 {} log10/min", p.s3);
        assert!(within(Literature::ABSOLUTE_S, p.final_s), "absolute threshold at {} s", p.final_s);
        assert!(p.knee_s > p.break_s + 300.0 && p.rms < 0.1, "{p:?}");
    }

    #[test]
    fn paper_phases_are_those_of_the_printed_equations() {
        // Eq. 14 as printed: the cones recover within seconds, the rods begin at tau_cone + 1 s = 601 s and fall
        // almost in a step; none of it tuned to the literature (a cone time constant of minutes, S2 0.2-0.24).
        let p = phases_after(TimeCourse::Paper, 1000.0, 300.0).expect("cone, S2 and S3 phases");
        assert!(p.cone_tau_s < Literature::CONE_TAU_S.0 / 2.0, "cone tau {} s", p.cone_tau_s);
        assert!((540.0..=660.0).contains(&p.break_s), "break at {} s", p.break_s);
        assert!(p.s2 > 3.0 * Literature::S2.1, "S2 {} log10/min, over three times the literature's", p.s2);
    }

    #[test]
    fn weaker_pre_adaptation_shortens_the_fitted_cone_phase_and_moves_the_break_earlier() {
        // Haig 1941, Hecht, Haig and Chase 1937 (the paper's Fig. 7): a dimmer, shorter white, a smaller E.
        let strong = phases_after(TimeCourse::Fitted, 1000.0, 300.0).unwrap();
        let weak = phases_after(TimeCourse::Fitted, 100.0, 20.0).expect("cone, S2 and S3 phases");
        assert!(
            weak.cone_tau_s < strong.cone_tau_s,
            "cone tau {} s, {} s after the full bleach",
            weak.cone_tau_s,
            strong.cone_tau_s
        );
        assert!(
            weak.break_s < strong.break_s - 120.0,
            "break at {} s, {} s after the full bleach",
            weak.break_s,
            strong.break_s
        );
    }

    #[test]
    fn bright_targets_are_seen_at_once_and_the_dimmest_never() {
        let op = StaticOperator::default();
        let mut setup = Tvi::standard(&op);
        setup.targets = vec![30.0, 1.0000001e-5];
        let d = run(&setup, &op, &Exact, TimeCourse::Paper).unwrap();
        assert_eq!(d[0].seen, Some(0.0));
        assert_eq!(d[1].seen, None, "a target equal to the background is never seen");
    }
}
