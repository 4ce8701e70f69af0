//! The display: inverse response for the viewer of the display, colour (Ledda et al. 2004, section 4.4, Eq. 12-13),
//! the display stage that follows them (the viewer of the display adapted to the picture), and the highlight shoulder
//! of SDR and HDR displays (docs/model.md §6, §7, §9 and §13).

use crate::colour::{self, Chromaticities, Mat3f};
use crate::photoreceptor::{relayed_luminance, Receptor};
use crate::{Frame, ModelError};

/// Default display adaptation level `L_da` in cd/m²: the paper uses "a value between 30 and 50" (after Eq. 13).
pub const DEFAULT_ADAPTATION: f32 = 40.0;

/// Default peak luminance of an SDR display, cd/m² (docs/model.md §6).
pub const DEFAULT_PEAK: f32 = 100.0;

/// Default knee of the highlight shoulder, as a fraction of the display peak (docs/model.md §6).
pub const DEFAULT_KNEE: f32 = 0.6;

/// Default peak luminance of an HDR display, cd/m²: the reference display of BT.2100 HLG and the usual HDR10
/// mastering peak (docs/model.md §9).
pub const DEFAULT_HDR_PEAK: f32 = 1000.0;

/// HDR reference white, cd/m² (ITU-R BT.2408: diffuse white, where SDR's 100% is placed in HDR).
pub const HDR_REFERENCE_WHITE: f32 = 203.0;

/// Default `L_da` of the viewer of an HDR display, cd/m²: the paper's 40 is 0.4 of the 100 cd/m² white of an SDR
/// display; the same share of BT.2408's HDR reference white (203 cd/m²) is 81, rounded to 80 (docs/model.md §9).
pub const DEFAULT_HDR_ADAPTATION: f32 = 80.0;

/// The sRGB transfer function (IEC 61966-2-1), which SDR output encodes display-relative linear values with:
/// `12.92 v` up to this linear value, ...
pub const SRGB_LINEAR_LIMIT: f32 = 0.003_130_8;
/// ... the slope of that linear segment, ...
pub const SRGB_LINEAR_SLOPE: f32 = 12.92;
/// ... and `1.055 v^(1 / 2.4) - 0.055` above it: the exponent's denominator,
pub const SRGB_GAMMA: f32 = 2.4;
/// the scale of the power segment,
pub const SRGB_SCALE: f32 = 1.055;
/// and its offset.
pub const SRGB_OFFSET: f32 = 0.055;

/// What an SDR output does with display luminance above its peak.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Highlights {
    /// A smooth shoulder above the knee, asymptotic to the peak ([`shoulder`]).
    #[default]
    Shoulder,
    /// The bare model: everything above the peak is clipped.
    Clip,
}

/// The display stage's expansion of the base around the key: `(base / key)^STAGE_GAMMA` (docs/model.md §13). For a
/// viewer of the display whose adaptation follows the displayed picture locally with weight `w`, response matching
/// (Eq. 12-13) gives `1 / (1 - alpha w)`; 3 is `w = 0.97`, chosen by measurement among 2, 2.5 and 3
/// (bench/RESULTS.md, "Pictures").
pub const STAGE_GAMMA: f32 = 3.0;

/// The display stage's semi-saturation, as a fraction of the peak: display luminance `X` becomes
/// `X W / (X + W)` (a Michaelis-Menten saturation, the display viewer's response limited by the display's range):
/// it approaches the peak and never reaches it (docs/model.md §13).
pub const STAGE_WHITE: f32 = 1.0;

/// The display stage's gain on the key before the saturation: a uniform field at `L_da` = 40 cd/m² shows at
/// `0.6 * 40 * 100 / (24 + 100) = 19.4` cd/m², about the display's middle grey (CIECAM02's background of 20% of the
/// white; docs/model.md §13).
pub const STAGE_KEY_GAIN: f32 = 0.6;

/// What follows Eq. (12)-(13) (docs/model.md §13).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Stage {
    /// The viewer of the display adapted to the picture: the base of the picture around the scene's key expanded
    /// as a nearly local adaptation of that viewer implies, then saturating towards the display's peak
    /// ([`stage_gain`]); betas 2.0 for cones and 5.83 for rods.
    #[default]
    Adapted,
    /// [`Stage::Adapted`] anchored to the display's white (the highest-luminance rule of Gilchrist et al. 1999):
    /// where the adapted stage would show the scene's brightest 1.5% ([`crate::scene_key::HIGHLIGHT_SHARE`]) above the
    /// shoulder's knee, the whole picture is lowered until they sit at the knee; a dimmer picture is left as it is.
    /// For daylight scenes, which the adapted stage shows with a third of their pixels in the shoulder
    /// (docs/model.md §13, "Daylight").
    Anchored,
    /// The printed chain alone: Eq. (12)-(13) with one global `sigma_disp`, betas 5.83 for cones and 2.0 for rods.
    Paper,
}

impl Stage {
    /// The cones and rods (Eq. 4) this stage's chain uses: which beta is whose (docs/model.md §4).
    pub fn receptors(self) -> [Receptor; 2] {
        match self {
            Stage::Adapted | Stage::Anchored => [Receptor::CONE, Receptor::ROD],
            Stage::Paper => [Receptor::CONE_PRINTED, Receptor::ROD_PRINTED],
        }
    }
}

/// The display stage's constants for one picture ([`DisplayViewer::key`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PictureKey {
    /// The paper's display luminance (Eq. 12-13) of a uniform field at the scene's key, cd/m².
    pub paper: f32,
    /// The gain on the key before the saturation ([`STAGE_KEY_GAIN`]).
    pub gain: f32,
    /// The semi-saturation `W`, `STAGE_WHITE * peak`, cd/m²; 0 for [`Stage::Paper`] (no stage).
    pub white: f32,
}

impl PictureKey {
    /// The key of the printed chain: no stage, every gain 1.
    pub const PAPER: Self = Self { paper: 1.0, gain: 1.0, white: 0.0 };
}

/// The display stage at one pixel (docs/model.md §13): the factor by which the pixel's display luminance (Eq. 12-13)
/// is multiplied, given `base`, the paper's display luminance of the pixel's own adaptation luminance (the same chain
/// with `Y = I_A`, [`paper_base`]), and `y`, the pixel's own (photopic) display luminance. With `r = base / key.paper`,
///
/// ```text
/// e = key.gain * r^(STAGE_GAMMA - 1),        X = e * y,        gain = e * W / (X + W)
/// ```
///
/// so the base becomes `key.gain * key.paper * r^STAGE_GAMMA` (expanded around the key: dark regions dark), the local
/// detail `Y / I_A` the model gives rides on it unchanged, and the result saturates towards `W` without reaching it;
/// the factor is one per pixel, so hue is kept. 1 exactly without a stage (`white` 0).
#[inline]
pub fn stage_gain(base: f32, y: f32, key: &PictureKey) -> f32 {
    if key.white == 0.0 {
        return 1.0;
    }
    let r = base / key.paper;
    let e = key.gain * r * r; // STAGE_GAMMA - 1 = 2
    e * key.white / (e * y.max(0.0) + key.white)
}

/// The paper's display luminance (Eq. 12-13, closed form) of a pixel whose luminance equals its adaptation
/// luminance: `mes * sigma_disp * I_A,cone / sigma_cone + (1 - mes) * sigma_disp * I_A,rod / sigma_rod`, cd/m². The
/// base of the picture that [`stage_gain`] maps; `sigma` is the eye's current half-saturation (Eq. 4, or the time
/// course's `sigma_t`).
#[inline]
pub fn paper_base(ia_cone: f32, ia_rod: f32, sigma_cone: f32, sigma_rod: f32, mes: f32, sigma_disp: f32) -> f32 {
    mes * relayed_luminance(ia_cone, sigma_cone, sigma_disp)
        + (1.0 - mes) * relayed_luminance(ia_rod, sigma_rod, sigma_disp)
}

/// The viewer of the display.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayViewer {
    /// Adaptation level `L_da` of the viewer of the display, cd/m².
    pub adaptation: f32,
    /// Peak luminance of the display, cd/m² (SDR output divides by it).
    pub peak: f32,
    /// What SDR output does above the peak.
    pub highlights: Highlights,
    /// Knee of the shoulder as a fraction of the peak, in (0, 1).
    pub knee: f32,
    /// What follows Eq. (12)-(13).
    pub stage: Stage,
}

impl Default for DisplayViewer {
    fn default() -> Self {
        Self {
            adaptation: DEFAULT_ADAPTATION,
            peak: DEFAULT_PEAK,
            highlights: Highlights::Shoulder,
            knee: DEFAULT_KNEE,
            stage: Stage::Adapted,
        }
    }
}

impl DisplayViewer {
    /// The viewer of an HDR display by default: [`DEFAULT_HDR_PEAK`], [`DEFAULT_HDR_ADAPTATION`], the shoulder.
    pub fn hdr() -> Self {
        Self { adaptation: DEFAULT_HDR_ADAPTATION, peak: DEFAULT_HDR_PEAK, ..Self::default() }
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !positive(self.adaptation) {
            return Err(ModelError::invalid("display adaptation", self.adaptation, "must be > 0 cd/m²"));
        }
        if !positive(self.peak) {
            return Err(ModelError::invalid("display peak", self.peak, "must be > 0 cd/m²"));
        }
        if !(self.knee > 0.0 && self.knee < 1.0) {
            return Err(ModelError::invalid("knee", self.knee, "must lie in (0, 1)"));
        }
        Ok(())
    }

    /// `sigma_disp`: the cones' half-saturation of the display viewer, Eq. (4) at `L_da` (text after Eq. 13), with
    /// the cones of this display's stage ([`Stage::receptors`]).
    pub fn sigma(&self) -> f32 {
        self.stage.receptors()[0].half_saturation(self.adaptation)
    }

    /// The display stage's constants for a picture whose paper display luminance (Eq. 12-13) of a uniform field at
    /// the scene's key is `paper` cd/m², and of one at the scene's highlights ([`crate::scene_key::SceneLight::
    /// highlight`]) `paper_high` ([`crate::StaticOperator::picture_key`]).
    pub fn key(&self, paper: f32, paper_high: f32) -> PictureKey {
        let paper = paper.max(f32::MIN_POSITIVE);
        let white = STAGE_WHITE * self.peak;
        match self.stage {
            Stage::Paper => PictureKey::PAPER,
            Stage::Adapted => PictureKey { paper, gain: STAGE_KEY_GAIN, white },
            Stage::Anchored => {
                // A uniform field at the highlights shows at `X = gain * r^3 * paper` before the saturation
                // ([`stage_gain`] with `r = paper_high / paper`), and the saturation `X W / (X + W)` reaches the knee
                // `k * peak` at `X = k peak W / (W - k peak)`: the gain that puts the one at the other, if lower.
                let r = paper_high.max(paper) / paper;
                let high = STAGE_KEY_GAIN * r * r * r * paper;
                let knee = self.knee * self.peak;
                let at_knee = knee * white / (white - knee);
                PictureKey { paper, gain: STAGE_KEY_GAIN * (at_knee / high).min(1.0), white }
            }
        }
    }

    /// [`DisplayViewer::to_sdr`] for every pixel of a frame of display luminance, in place (a second frame-sized buffer
    /// would cost its memory and, in a fresh process, a page fault every 4 KiB).
    pub fn frame_to_sdr(&self, frame: Frame) -> Vec<[f32; 3]> {
        let (mut pixels, display) = (frame.into_pixels(), *self);
        // `move`: the closure's own copy of the display, kept in registers (see `StaticOperator::respond_in_place`).
        crate::schedule::for_each_row(&mut pixels, 4096, move |_, run| display.run_to_sdr(run));
        pixels
    }

    /// [`DisplayViewer::to_sdr`] for every pixel of `run`, in place. Not generic and never inlined: the loop is compiled
    /// (and vectorized) here, whatever the crate that calls it (inlined into a caller's closures, the compiler may
    /// turn it into a scalar call per pixel).
    #[inline(never)]
    pub fn run_to_sdr(&self, run: &mut [[f32; 3]]) {
        let display = *self;
        run.iter_mut().for_each(|p| *p = display.to_sdr(*p));
    }

    /// Display luminance (cd/m²) to a display-relative linear value in [0, 1] for an SDR encoder: divide by the
    /// peak, then the shoulder or the clip.
    #[inline]
    pub fn to_sdr(&self, rgb: [f32; 3]) -> [f32; 3] {
        // One division per frame, not three per pixel (the divider bounds this loop); within an ulp of `c / peak`.
        let per_peak = 1.0 / self.peak;
        let v = rgb.map(|c| (c * per_peak).max(0.0));
        match self.highlights {
            Highlights::Clip => v.map(|c| c.min(1.0)),
            Highlights::Shoulder => {
                // Without a branch (pixels on both sides of the knee mix in a picture; mispredicted, the branch cost
                // more than the power): at or below the knee `shoulder_above(knee) / knee` is exactly 1.
                let over = v[0].max(v[1]).max(v[2]).max(self.knee);
                let k = shoulder_above(over, self.knee) / over;
                v.map(|c| (c * k).min(1.0))
            }
        }
    }
}

/// An HDR display: the [`DisplayViewer`] (its viewer, peak and shoulder) and its primaries, BT.2020 (ITU-R BT.2100).
///
/// Its output is display luminance in cd/m², linear, in the display's primaries, for a PQ or HLG encoder or a linear
/// EXR: the working-space pixel converted to BT.2020, then limited to the peak as [`DisplayViewer::to_sdr`] limits an SDR
/// display (the shoulder on the largest channel, or the clip), in cd/m² instead of a fraction of the peak. With the
/// default knee the shoulder begins at 600 cd/m², six times an SDR display's peak: the whole SDR range is shown at
/// the model's own luminance, and only highlights are rolled off towards the peak (docs/model.md §9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HdrDisplay {
    /// The viewer, the peak and what happens above it.
    pub display: DisplayViewer,
    /// Working space (linear Rec. 709) to linear BT.2020 RGB.
    to_output: Mat3f,
}

impl HdrDisplay {
    /// An HDR display with BT.2020 primaries.
    pub fn bt2020(display: DisplayViewer) -> Self {
        let m = Chromaticities::REC2020.from_working_space().expect("BT.2020 is a valid colour space");
        Self { display, to_output: colour::to_f32(&m) }
    }

    /// The primaries of the output.
    pub fn primaries(&self) -> Chromaticities {
        Chromaticities::REC2020
    }

    /// Display luminance (working space, cd/m²) to what the HDR display shows: BT.2020 RGB in cd/m², within
    /// [0, peak]. BT.2020 holds every working-space colour (each of its channels is a positive blend of the
    /// working-space ones), so nothing is clipped by the gamut.
    #[inline]
    pub fn to_hdr(&self, rgb: [f32; 3]) -> [f32; 3] {
        let peak = self.display.peak;
        self.display.to_sdr(colour::apply_f32(&self.to_output, rgb)).map(|c| c * peak)
    }

    /// [`HdrDisplay::to_hdr`] for every pixel of `run`, in place (compiled here, as [`DisplayViewer::run_to_sdr`]).
    #[inline(never)]
    pub fn run_to_hdr(&self, run: &mut [[f32; 3]]) {
        let hdr = *self;
        run.iter_mut().for_each(|p| *p = hdr.to_hdr(*p));
    }

    /// [`HdrDisplay::to_hdr`] for every pixel of a frame of display luminance, in place.
    pub fn frame_to_hdr(&self, frame: Frame) -> Frame {
        let (w, h, hdr) = (frame.width(), frame.height(), *self);
        let mut pixels = frame.into_pixels();
        crate::schedule::for_each_row(&mut pixels, 4096, move |_, run| hdr.run_to_hdr(run));
        Frame::new(w, h, pixels).expect("same size")
    }
}

/// The highlight shoulder of docs/model.md §6: identity up to the knee `k`, then
/// `k + (1 - k) (1 - (v / k)^(-k / (1 - k)))`: continuous with a continuous first derivative at the knee
/// (slope `k / v` of the power term equals 1 there), asymptotic to 1, and a power law in `v`, so highlights far above
/// the peak keep their relative detail (with `k = 0.6`, 99.5% of the peak is reached only at 11× the peak; an
/// exponential shoulder reaches it at 1.7× and leaves 7-18% of the pixels of bright interiors at the peak).
/// It is applied to the largest channel and the pixel scaled by the same factor, so hue is kept.
#[inline]
pub fn shoulder(v: f32, k: f32) -> f32 {
    if v <= k {
        v
    } else {
        shoulder_above(v, k)
    }
}

/// The shoulder's curve for `v >= k`; exactly `k` at `v = k` (the fast power of 1 is exactly 1).
#[inline]
fn shoulder_above(v: f32, k: f32) -> f32 {
    k + (1.0 - k) * (1.0 - crate::fastmath::powf(v / k, -k / (1.0 - k)))
}

/// Ledda et al. 2004, Eq. (12), (13) and the colour rule after them, for one pixel:
/// `RGB_out = RGB_in * (Y_coneO / Y) + Y_rodO`, display luminance in cd/m².
///
/// With the closed form of the inverse response (docs/model.md §4), `Y_coneO / Y = mes * sigma_disp / sigma_cone`
/// and `Y_rodO = (1 - mes) * sigma_disp * Y' / sigma_rod`: the rods add achromatic light, so colour fades in the
/// dark. `rgb` is the scene pixel in cd/m², `y_rod` its scotopic luminance.
#[inline]
pub fn display_pixel(
    rgb: [f32; 3],
    y_rod: f32,
    sigma_cone: f32,
    sigma_rod: f32,
    mes: f32,
    sigma_disp: f32,
) -> [f32; 3] {
    display_pixel_tinted(rgb, y_rod, sigma_cone, sigma_rod, mes, sigma_disp, [1.0; 3])
}

/// [`display_pixel`] with the rods' light drawn in the colour `rod_rgb` (linear RGB of luminance 1): `[1, 1, 1]` is
/// the paper's achromatic rods, bit for bit; [`crate::blueshift::rod_rgb`] the blue shift (docs/model.md §12).
#[inline]
pub fn display_pixel_tinted(
    rgb: [f32; 3],
    y_rod: f32,
    sigma_cone: f32,
    sigma_rod: f32,
    mes: f32,
    sigma_disp: f32,
    rod_rgb: [f32; 3],
) -> [f32; 3] {
    let cone_gain = mes * relayed_luminance(1.0, sigma_cone, sigma_disp);
    let rod = (1.0 - mes) * relayed_luminance(y_rod, sigma_rod, sigma_disp);
    std::array::from_fn(|i| rgb[i] * cone_gain + rod * rod_rgb[i])
}

/// How one frame is shown: `sigma_disp`, the colour of the rods' light and the picture's key, the constants of
/// [`FrameDisplay::pixel`] (the operator's and the adapter's, [`crate::StaticOperator::frame_display`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameDisplay {
    /// `sigma_disp` (Eq. 4 at `L_da`, text after Eq. 13).
    pub sigma_disp: f32,
    /// The colour of the rods' light ([`display_pixel_tinted`]).
    pub rod_rgb: [f32; 3],
    /// The display stage's key ([`PictureKey::PAPER`]: none).
    pub key: PictureKey,
}

impl FrameDisplay {
    /// One pixel, scene (cd/m²) to display luminance (cd/m²): Eq. (12), (13) and the colour rule
    /// ([`display_pixel_tinted`]), then the display stage ([`stage_gain`] of the pixel's [`paper_base`]), given its
    /// adaptation luminances `ia` and half-saturations `sigma` (cones, rods) and its mesopic factor `mes`.
    #[inline]
    pub fn pixel(&self, rgb: [f32; 3], y_rod: f32, ia: [f32; 2], sigma: [f32; 2], mes: f32) -> [f32; 3] {
        let shown = display_pixel_tinted(rgb, y_rod, sigma[0], sigma[1], mes, self.sigma_disp, self.rod_rgb);
        if self.key.white == 0.0 {
            return shown;
        }
        let base = paper_base(ia[0], ia[1], sigma[0], sigma[1], mes, self.sigma_disp);
        let gain = stage_gain(base, colour::photopic(shown), &self.key);
        shown.map(|c| c * gain)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_base_blends_cones_and_rods_by_the_mesopic_factor_by_hand() {
        // Cones: 10 * 2 / 4 = 5 cd/m²; rods: 10 * 3 / 1 = 30; a quarter cones: 0.25 * 5 + 0.75 * 30 = 23.75.
        assert!((paper_base(2.0, 3.0, 4.0, 1.0, 0.25, 10.0) - 23.75).abs() < 1e-5);
        assert!((paper_base(2.0, 3.0, 4.0, 1.0, 1.0, 10.0) - 5.0).abs() < 1e-6, "photopic: the cones alone");
        assert!((paper_base(2.0, 3.0, 4.0, 1.0, 0.0, 10.0) - 30.0).abs() < 1e-5, "scotopic: the rods alone");
    }

    #[test]
    fn a_frame_to_sdr_is_each_pixel_to_sdr() {
        // Pixels below, at and above the knee and the peak, on more rows than one task's run.
        let d = DisplayViewer::default();
        let pixels: Vec<[f32; 3]> = (0..3 * 4096).map(|i| [(i % 250) as f32, 0.5 * (i % 97) as f32, 300.0]).collect();
        let expected: Vec<[f32; 3]> = pixels.iter().map(|&p| d.to_sdr(p)).collect();
        let frame = Frame::new(64, 3 * 64, pixels).unwrap();
        assert_eq!(d.frame_to_sdr(frame), expected);
    }

    #[test]
    fn a_tinted_pixel_by_hand_and_an_hdr_run_is_each_pixel_to_hdr() {
        // Cones: 0.5 * 10 / 4 = 1.25 per unit of RGB; rods: 0.5 * 10 * 3 / 1 = 15, drawn in (0.5, 1, 2).
        let p = display_pixel_tinted([2.0, 4.0, 8.0], 3.0, 4.0, 1.0, 0.5, 10.0, [0.5, 1.0, 2.0]);
        for (got, want) in p.iter().zip([2.5 + 7.5, 5.0 + 15.0, 10.0 + 30.0]) {
            assert!((got - want).abs() < 1e-4, "{p:?}");
        }
        let hdr = HdrDisplay::bt2020(DisplayViewer::hdr());
        let pixels: Vec<[f32; 3]> = (0..300).map(|i| [i as f32 * 7.0, 50.0, i as f32]).collect();
        let mut run = pixels.clone();
        hdr.run_to_hdr(&mut run);
        assert_eq!(run, pixels.iter().map(|&p| hdr.to_hdr(p)).collect::<Vec<_>>());
    }

    #[test]
    fn a_display_is_valid_only_with_a_positive_finite_adaptation_and_peak_and_a_knee_inside_0_1() {
        let d = DisplayViewer::default();
        assert!(d.validate().is_ok());
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert!(DisplayViewer { adaptation: bad, ..d }.validate().is_err(), "adaptation {bad}");
            assert!(DisplayViewer { peak: bad, ..d }.validate().is_err(), "peak {bad}");
        }
        for bad in [0.0, 1.0, -0.5, 1.5, f32::NAN] {
            assert!(DisplayViewer { knee: bad, ..d }.validate().is_err(), "knee {bad}");
        }
        for good in [1e-3, 1e4] {
            assert!(DisplayViewer { adaptation: good, peak: good, knee: 0.999, ..d }.validate().is_ok(), "{good}");
        }
    }

    #[test]
    fn shoulder_is_smooth_and_bounded() {
        let k = 0.6;
        assert_eq!(shoulder(0.5, k), 0.5);
        let eps = 1e-3;
        let slope = (shoulder(k + eps, k) - shoulder(k, k)) / eps;
        assert!((slope - 1.0).abs() < 3e-3, "C1 at the knee: {slope}");
        // By hand: v = 1.2, k = 0.6: exponent -1.5, 0.6 + 0.4 (1 - 2^-1.5) = 0.858579.
        assert!((shoulder(1.2, k) - 0.858_579).abs() < 1e-5);
        // 99.5% of the peak at about 11x the peak: (v/k)^-1.5 = 0.0125 -> v = 0.6 * 18.566 = 11.14.
        assert!((shoulder(11.14, k) - 0.995).abs() < 1e-4);
        assert!(shoulder(1e6, k) <= 1.0);
        let mut last = 0.0;
        for i in 0..1000 {
            let s = shoulder(i as f32 * 0.01, k);
            assert!(s >= last);
            last = s;
        }
    }

    #[test]
    fn below_the_knee_the_sdr_value_is_the_scaled_one_exactly() {
        let d = DisplayViewer::default();
        assert_eq!(shoulder_above(d.knee, d.knee), d.knee);
        for v in [0.0, 1e-9, 0.01, 0.3, 0.59, d.knee] {
            let rgb = [v * d.peak, 0.5 * v * d.peak, 0.0];
            assert_eq!(d.to_sdr(rgb), rgb.map(|c| c * (1.0 / d.peak)), "{v}");
        }
    }

    #[test]
    fn sdr_keeps_hue_under_the_shoulder() {
        let d = DisplayViewer::default();
        let out = d.to_sdr([200.0, 100.0, 50.0]);
        assert!(out[0] < 1.0 && out[0] > d.knee);
        assert!((out[1] / out[0] - 0.5).abs() < 1e-5 && (out[2] / out[0] - 0.25).abs() < 1e-5);
        let clip = DisplayViewer { highlights: Highlights::Clip, ..d };
        assert_eq!(clip.to_sdr([200.0, 50.0, -1.0]), [1.0, 0.5, 0.0]);
    }

    #[test]
    fn fully_photopic_pixel_at_its_adaptation_level_shows_at_the_display_level() {
        // Y = I_A = L_da: sigma_cone = sigma_disp, so Y_out = Y (docs/model.md §6: "a region at L_da shows at L_da").
        let d = DisplayViewer::default();
        let sigma = Receptor::CONE.half_saturation(40.0);
        let out = display_pixel([40.0; 3], 0.0, sigma, 1.0, 1.0, d.sigma());
        assert!(out.iter().all(|v| (v - 40.0).abs() < 1e-3), "{out:?}");
    }

    #[test]
    fn hdr_display_by_hand() {
        let hdr = HdrDisplay::bt2020(DisplayViewer::hdr());
        assert_eq!((hdr.display.peak, hdr.display.adaptation, hdr.display.knee), (1000.0, 80.0, 0.6));
        // Below the knee (600 cd/m²) the model's luminance is kept: grey stays grey (BT.2020 rows sum to 1), and
        // far above an SDR peak.
        for l in [0.0, 0.05, 100.0, 500.0, 599.0] {
            let out = hdr.to_hdr([l; 3]);
            assert!(out.iter().all(|v| (v - l).abs() <= 1e-4 * l.max(1.0)), "{l}: {out:?}");
        }
        // Working-space red of 100 cd/m² in BT.2020: BT.2087's first column, times 100.
        let red = hdr.to_hdr([100.0, 0.0, 0.0]);
        for (v, e) in red.iter().zip([62.74, 6.91, 1.64]) {
            assert!((v - e).abs() < 0.01, "{red:?}");
        }
        // Grey of 2000 cd/m²: v = 2 peaks, 0.6 + 0.4 (1 - (2 / 0.6)^-1.5) = 0.934272 of the peak.
        let out = hdr.to_hdr([2000.0; 3]);
        assert!(out.iter().all(|v| (v - 934.272).abs() < 0.05), "{out:?}");
        // Nothing above the peak, however bright; the clip is the bare model up to the peak.
        assert!(hdr.to_hdr([1e9, 1e8, 0.0]).iter().all(|&v| v <= 1000.0));
        let clip = HdrDisplay::bt2020(DisplayViewer { highlights: Highlights::Clip, ..DisplayViewer::hdr() });
        assert_eq!(clip.to_hdr([2000.0; 3]), [1000.0; 3]);
        let at = clip.to_hdr([999.0; 3]);
        assert!(at.iter().all(|v| (v - 999.0).abs() < 1e-3), "{at:?}");
    }

    #[test]
    fn hdr_viewer_sees_a_region_at_its_adaptation_at_that_level() {
        // Y = I_A = L_da = 80: shown at 80 cd/m²; a region at 1000 cd/m² shows (80 / 40)^0.69 = 1.613 times as
        // bright as for the SDR viewer at 40 (Eq. 4, 12: sigma_disp grows as L_da^0.69).
        let (sdr, hdr) = (DisplayViewer::default(), DisplayViewer::hdr());
        let sigma = Receptor::CONE.half_saturation(80.0);
        let out = display_pixel([80.0; 3], 0.0, sigma, 1.0, 1.0, hdr.sigma());
        assert!(out.iter().all(|v| (v - 80.0).abs() < 1e-3), "{out:?}");
        let s = Receptor::CONE.half_saturation(1000.0);
        let ratio = display_pixel([1000.0; 3], 0.0, s, 1.0, 1.0, hdr.sigma())[0]
            / display_pixel([1000.0; 3], 0.0, s, 1.0, 1.0, sdr.sigma())[0];
        assert!((ratio - 2f32.powf(0.69)).abs() < 1e-4, "{ratio}");
    }

    #[test]
    fn stage_gain_by_hand() {
        // Key shown by the paper at 40 cd/m², gain 0.6, W = 100. A pixel at the key (base 40, y 40): r = 1, e = 0.6,
        // gain 0.6 * 100 / (24 + 100) = 0.483871. Base 4 (r = 0.1), y 4: e = 0.006, 0.6 / 100.024 = 0.0059986.
        // Base 400 (r = 10), y 400: e = 60, 6000 / 24100 = 0.248963. Base 40 with detail, y 80: 60 / 148 = 0.405405.
        let key = DisplayViewer::default().key(40.0, 40.0);
        assert_eq!((key.paper, key.gain, key.white), (40.0, 0.6, 100.0));
        for (base, y, gain) in
            [(40.0, 40.0, 0.483_871), (4.0, 4.0, 0.005_998_6), (400.0, 400.0, 0.248_963), (40.0, 80.0, 0.405_405)]
        {
            let g = stage_gain(base, y, &key);
            assert!((g / gain - 1.0).abs() < 1e-4, "{base}, {y}: {g}");
        }
        // The printed chain has no stage: every gain is 1 exactly.
        let paper = DisplayViewer { stage: Stage::Paper, ..DisplayViewer::default() }.key(40.0, 40.0);
        assert_eq!(paper, PictureKey::PAPER);
        assert!([1e-9, 0.3, 40.0, 1e9].iter().all(|&b| stage_gain(b, b, &paper) == 1.0));
    }

    #[test]
    fn the_paper_stage_reads_the_betas_the_other_way() {
        // Cones 5.83 and rods 2.0 for the printed chain (sigma_disp 74.317 at 40 cd/m²); 2.0 and 5.83 otherwise
        // (25.502): the cones' beta cancels from photopic results, the rods show 8.5 = (5.83 / 2)^2 times darker.
        let paper = DisplayViewer { stage: Stage::Paper, ..DisplayViewer::default() };
        assert!((paper.sigma() - 74.317).abs() < 1e-2 && (DisplayViewer::default().sigma() - 25.502).abs() < 1e-2);
        assert_eq!(Stage::Paper.receptors()[0].beta, 5.83);
        assert_eq!(Stage::Adapted.receptors()[1].beta, 5.83);
    }

    #[test]
    fn scotopic_pixel_is_grey() {
        let out = display_pixel([0.001, 0.0002, 0.0001], 0.0005, 1.0, 0.1, 0.0, 74.3);
        assert!(out[0] == out[1] && out[1] == out[2] && out[0] > 0.0);
    }
}
