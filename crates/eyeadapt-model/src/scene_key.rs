//! What the display stage takes from a scene (docs/model.md §13): the log-averages of its photopic and scotopic
//! luminance (the key) and its highlights, a high percentile of its photopic luminance, over the pixels that have
//! light. Gathered per chunk of pixels and merged in order, so the result is the same for any thread count.

/// Bins of the highlights' histogram per unit of `ln` luminance: a bin is 3% wide.
const BINS_PER_LN: f32 = 32.0;
/// The histogram spans `ln` luminance from this ...
const LN_LOW: f32 = -14.0; // ln 1e-6, the luminance floor
/// ... over this many units, to 8.9e6 cd/m² (`e^16`); brighter light counts in the top bin.
const LN_SPAN: f32 = 30.0;
const BINS: usize = (LN_SPAN * BINS_PER_LN) as usize;

/// The share of the lit pixels above the highlights' luminance: the brightest 1.5%, what the anchored display stage lets
/// into the shoulder above the display's white (docs/model.md §13).
pub const HIGHLIGHT_SHARE: f64 = 0.015;

/// Sums of `ln` luminance and, where the highlights are wanted, a histogram of the photopic one, for a part of a
/// scene or all of it.
#[derive(Clone, Debug)]
pub struct SceneLight {
    /// Pixels counted (those with light).
    pub count: usize,
    /// Sum of `ln` photopic luminance (Eq. 6), cd/m².
    pub sum_cone: f64,
    /// Sum of `ln` scotopic luminance (Eq. 7).
    pub sum_rod: f64,
    histogram: Option<Box<[u32; BINS]>>,
}

impl SceneLight {
    /// Nothing counted yet; with the highlights' histogram if `highlights` (only the anchored stage uses them, and
    /// the key is taken every frame of a sequence).
    pub fn new(highlights: bool) -> Self {
        Self { count: 0, sum_cone: 0.0, sum_rod: 0.0, histogram: highlights.then(|| Box::new([0; BINS])) }
    }

    /// Count a pixel with light, given the `ln` of its photopic and scotopic luminance.
    #[inline]
    pub fn add(&mut self, ln_cone: f32, ln_rod: f32) {
        self.count += 1;
        self.sum_cone += f64::from(ln_cone);
        self.sum_rod += f64::from(ln_rod);
        if let Some(histogram) = &mut self.histogram {
            let bin = ((ln_cone - LN_LOW) * BINS_PER_LN).clamp(0.0, (BINS - 1) as f32) as usize;
            histogram[bin] += 1;
        }
    }

    /// Both parts together.
    pub fn merge(mut self, other: SceneLight) -> SceneLight {
        self.count += other.count;
        self.sum_cone += other.sum_cone;
        self.sum_rod += other.sum_rod;
        if let (Some(a), Some(b)) = (&mut self.histogram, &other.histogram) {
            a.iter_mut().zip(b.iter()).for_each(|(a, b)| *a += b);
        }
        self
    }

    /// The log-averages of photopic and scotopic luminance, at least `floor`; 1 cd/m² for a scene without light
    /// (whose pixels show black whatever the key).
    pub fn key(&self, floor: f32) -> (f32, f32) {
        let n = self.count.max(1) as f64;
        let mean = |sum: f64| ((sum / n).exp() as f32).max(floor);
        (mean(self.sum_cone), mean(self.sum_rod))
    }

    /// The photopic luminance above which the brightest [`HIGHLIGHT_SHARE`] of the lit pixels lie: the upper edge of
    /// the histogram's bin that holds that rank, cd/m² (3% resolution); 0 for a scene without light, `None` where
    /// the highlights were not gathered ([`SceneLight::new`]).
    pub fn highlight(&self) -> Option<f32> {
        let histogram = self.histogram.as_ref()?;
        let rank = (HIGHLIGHT_SHARE * self.count as f64) as u64;
        let mut above = 0u64;
        for (bin, &n) in histogram.iter().enumerate().rev() {
            above += u64::from(n);
            if above > rank {
                return Some((LN_LOW + (bin + 1) as f32 / BINS_PER_LN).exp());
            }
        }
        Some(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_is_the_log_average_and_the_highlight_the_brightest_share() {
        // 100 pixels: 97 at 10 cd/m², 3 at 1000. The key (photopic) is exp((97 ln 10 + 3 ln 1000) / 100) = 10^1.06
        // = 11.48; the brightest 1.5% (a pixel and a half) lie among the three at 1000, so the highlight is 1000 within a bin.
        let mut a = SceneLight::new(true);
        let mut b = SceneLight::new(true);
        for i in 0..100 {
            let l: f32 = if i < 97 { 10.0 } else { 1000.0 };
            let part = if i % 2 == 0 { &mut a } else { &mut b };
            part.add(l.ln(), (2.0 * l).ln());
        }
        let all = a.merge(b);
        let (cone, rod) = all.key(1e-6);
        assert!((cone - 11.482).abs() < 1e-3 && (rod - 22.964).abs() < 2e-3, "{cone} {rod}");
        let h = all.highlight().unwrap();
        assert!(h >= 1000.0 && h < 1000.0 * (1.0 / BINS_PER_LN).exp() * 1.0001, "{h}");
    }

    #[test]
    fn the_highlight_is_the_brightest_shares_lower_end_and_the_brightest_bin_holds_any_light() {
        // 100 pixels: 1 at 10⁴ cd/m², 2 at 10³, 97 at 10. The brightest 1.5% (1.5 pixels) reach into the two at 10³:
        // the highlight is 10³, not the single brightest pixel.
        let mut light = SceneLight::new(true);
        for l in [1e4f32].iter().chain(&[1e3; 2]).chain(&[10.0; 97]) {
            light.add(l.ln(), l.ln());
        }
        let h = light.highlight().unwrap();
        assert!((1e3..1e3 * 1.04).contains(&h), "{h}");
        // Light beyond the histogram's span (a 10⁹ cd/m² sun) counts in its top bin, without a fault.
        let mut sun = SceneLight::new(true);
        sun.add(1e9f32.ln(), 1e9f32.ln());
        assert!(
            (sun.highlight().unwrap() / (LN_LOW + LN_SPAN).exp() - 1.0).abs() < 1e-5,
            "{}",
            sun.highlight().unwrap()
        );
    }

    #[test]
    fn a_scene_without_light_has_no_highlight_and_a_key_of_one() {
        let none = SceneLight::new(true);
        assert_eq!(none.highlight(), Some(0.0));
        assert_eq!(SceneLight::new(false).highlight(), None, "not gathered");
        assert_eq!(none.key(1e-6), (1.0, 1.0));
    }
}
