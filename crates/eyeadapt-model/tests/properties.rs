//! Physical invariants of the model on random inputs (proptest).

use eyeadapt_model::display::display_pixel;
use eyeadapt_model::filter::{AdaptationFilter, BilateralGrid, BilateralKernel, Exact};
use eyeadapt_model::photoreceptor::Receptor;
use eyeadapt_model::{colour, mesopic::mesopic_factor, Frame, Plane, StaticOperator};
use proptest::prelude::*;

/// A luminance from 1e-7 to 1e7 cd/m², log-uniform.
fn luminance() -> impl Strategy<Value = f32> {
    (-7.0f32..7.0).prop_map(|e| 10f32.powf(e))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any finite scene maps to a finite display image, inside [0, peak] after the SDR stage.
    #[test]
    fn output_is_finite_and_within_the_display(
        w in 1usize..12, h in 1usize..12,
        values in proptest::collection::vec((luminance(), 0.0f32..1.0, 0.0f32..1.0), 144),
    ) {
        let px: Vec<[f32; 3]> = values.iter().take(w * h).map(|&(l, a, b)| [l, l * a, l * b]).collect();
        let scene = Frame::new(w, h, px).unwrap();
        let op = StaticOperator::default();
        for filter in [&Exact as &dyn AdaptationFilter, &BilateralGrid::forced()] {
            let m = op.map(&scene, filter).unwrap();
            for &p in m.display.pixels() {
                prop_assert!(p.iter().all(|c| c.is_finite() && *c >= 0.0), "{p:?}");
                let s = op.display.to_sdr(p);
                prop_assert!(s.iter().all(|c| (0.0..=1.0).contains(c)), "{s:?}");
            }
        }
    }

    /// At the same adaptation, a brighter scene pixel never gives a darker display pixel (Eq. 2, 3, 12, 13).
    #[test]
    fn brighter_never_darker_at_the_same_adaptation(y in luminance(), k in 1.0f32..100.0, ia_c in luminance(), ia_r in luminance()) {
        let sigma_disp = Receptor::CONE.half_saturation(40.0);
        let (sc, sr, mes) = (Receptor::CONE.half_saturation(ia_c), Receptor::ROD.half_saturation(ia_r), mesopic_factor(ia_c));
        let grey = |l: f32| display_pixel([l; 3], colour::scotopic([l; 3]), sc, sr, mes, sigma_disp);
        let (a, b) = (grey(y), grey(y * k));
        prop_assert!(b[1] >= a[1], "{a:?} -> {b:?}");
    }

    /// The bilateral filter of a constant image is that constant, for both strategies.
    #[test]
    fn filter_of_a_constant_is_the_constant(l in luminance(), w in 1usize..40, h in 1usize..40, sigma in 0.5f32..20.0) {
        let p = Plane::new(w, h, vec![l; w * h]).unwrap();
        let k = BilateralKernel { sigma_s: sigma, sigma_g_relative: 0.15 };
        for filter in [&Exact as &dyn AdaptationFilter, &BilateralGrid::forced()] {
            let out = filter.filter(&p, &k);
            prop_assert!(out.values().iter().all(|v| (v / l - 1.0).abs() < 1e-4), "{}", filter.name());
        }
    }
}
