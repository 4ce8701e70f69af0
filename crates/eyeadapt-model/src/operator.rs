//! The static local operator of Ledda et al. 2004, section 4: a scene in cd/m² to display luminance in cd/m².
//!
//! 1. photopic `Y` and scotopic `Y'` (Eq. 6, 7), [`local::luminance_planes`];
//! 2. local adaptation `I_A` of cones and rods, the bilateral filter (Eq. 8-10), [`local::adaptation_maps`];
//! 3. half-saturation `sigma` (Eq. 4, 5), mesopic factor (Eq. 11), cone and rod response and the display's inverse
//!    response (Eq. 1-3, 12, 13), colour ([`display::display_pixel`]);
//! 4. the display stage (docs/model.md §13): the viewer of the display adapted to the picture, the base of the
//!    picture around the scene's key ([`StaticOperator::picture_key`]) mapped by [`display::stage_gain`]; none with
//!    [`display::Stage::Paper`].
//!
//! Beyond the paper, each off by default:
//! - `glare` (docs/model.md §11): before step 1 the scene is replaced by what the retina receives, the eye's scatter
//!   of every pixel's light added ([`glare::apply`]), so the veil raises the adaptation too;
//! - `acuity` (docs/model.md §10): after step 3 the display image is blurred locally to the acuity of each pixel's
//!   cone adaptation luminance ([`acuity::apply`]). After, not before the response: `I_A` is an edge-preserving
//!   filter of the sharp scene, and a response to a blurred scene against it would draw the lost detail back in as
//!   local contrast;
//! - `blue_shift` (docs/model.md §12, a depiction convention): in step 3 the rods' light is drawn blue
//!   ([`blueshift::rod_rgb`]) instead of achromatic.

use crate::display::{self, DisplayViewer};
use crate::filter::{AdaptationFilter, BilateralKernel};
use crate::fov::FieldOfView;
use crate::frame::{Frame, Plane};
use crate::glare::{self, Glare};
use crate::local::{self, AdaptationMaps, SpatialSigma, SIGMA_G_RELATIVE};
use crate::mesopic::mesopic_factor_log10;
use crate::photoreceptor::Receptor;
use crate::scene_key::SceneLight;
use crate::{acuity, blueshift, colour, fastmath, schedule, ModelError};

/// The parameters of the static operator; `Default` is the paper's model with the decisions of docs/model.md.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticOperator {
    /// Spatial sigma of the bilateral filter (Eq. 8).
    pub sigma_s: SpatialSigma,
    /// `sigma_g / I_s` of the range kernel (Eq. 10).
    pub sigma_g_relative: f32,
    /// Cone constants (Eq. 2, 4).
    pub cone: Receptor,
    /// Rod constants (Eq. 3, 4).
    pub rod: Receptor,
    /// The display and its viewer (Eq. 12, 13).
    pub display: DisplayViewer,
    /// The horizontal field of view the image spans (beyond the paper; used by `acuity` and `glare`).
    pub fov: FieldOfView,
    /// Acuity loss at low luminance (beyond the paper, [`acuity`]); off in the paper's model.
    pub acuity: bool,
    /// Veiling glare, the eye's scatter added to the scene before adaptation, for this eye (beyond the paper,
    /// [`glare`]); `None`, off, in the paper's model.
    pub glare: Option<Glare>,
    /// The blue shift, the rods' light drawn blue: a depiction convention, not physiology ([`blueshift`]); off in
    /// the paper's model.
    pub blue_shift: bool,
    /// The fast neural gain of light adaptation over time (beyond the paper, [`crate::adapter::FAST_GAIN_RANGE`]):
    /// a frame never shows the eye more than that range more sensitive than adapted to the frame's own light; off in
    /// the paper's model (Eq. 15 alone). No effect on a still.
    pub fast_gain: bool,
}

impl Default for StaticOperator {
    fn default() -> Self {
        Self::for_display(DisplayViewer::default())
    }
}

impl StaticOperator {
    /// The default operator for `display`, with the cones and rods of its stage ([`display::Stage::receptors`]).
    pub fn for_display(display: DisplayViewer) -> Self {
        let [cone, rod] = display.stage.receptors();
        Self {
            sigma_s: SpatialSigma::default(),
            sigma_g_relative: SIGMA_G_RELATIVE,
            cone,
            rod,
            display,
            fov: FieldOfView::default(),
            acuity: false,
            glare: None,
            blue_shift: false,
            fast_gain: true,
        }
    }
}

/// The output of the operator.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapped {
    /// Display luminance, linear Rec. 709 RGB in cd/m².
    pub display: Frame,
    /// The adaptation luminance of cones and rods (cd/m²), for inspection.
    pub adaptation: AdaptationMaps,
}

impl StaticOperator {
    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.sigma_s.validate()?;
        if !(self.sigma_g_relative.is_finite() && self.sigma_g_relative >= local::MIN_SIGMA_G_RELATIVE) {
            return Err(ModelError::invalid("sigma_g", self.sigma_g_relative, "must be at least 0.001"));
        }
        for r in [self.cone, self.rod] {
            if !(r.alpha.is_finite() && r.beta.is_finite() && r.beta > 0.0) {
                return Err(ModelError::invalid("beta", r.beta, "must be > 0"));
            }
        }
        self.fov.validate()?;
        if let Some(g) = &self.glare {
            g.validate()?;
        }
        self.display.validate()
    }

    /// This operator with the printed chain alone: no display stage, the betas of that reading
    /// ([`display::Stage::Paper`]) and no fast gain (Eq. 15 alone). The paper's experiments (`validation`) run on
    /// it, the chain they were made for.
    pub fn printed_chain(&self) -> Self {
        let display = DisplayViewer { stage: display::Stage::Paper, ..self.display };
        let [cone, rod] = display.stage.receptors();
        Self { display, cone, rod, fast_gain: false, ..*self }
    }

    /// The least share of the half-saturation adapted to a frame's own light that its display shows: `1 /`
    /// [`crate::adapter::FAST_GAIN_RANGE`] with the fast gain on, 0 (no floor) off.
    pub fn fast_floor(&self) -> f32 {
        if self.fast_gain {
            1.0 / crate::adapter::FAST_GAIN_RANGE
        } else {
            0.0
        }
    }

    /// The bilateral kernel for a frame of this size.
    pub fn kernel(&self, width: usize, height: usize) -> BilateralKernel {
        BilateralKernel { sigma_s: self.sigma_s.pixels(width, height), sigma_g_relative: self.sigma_g_relative }
    }

    /// Map a scene (linear Rec. 709 RGB, cd/m²) to display luminance (cd/m²), computing `I_A` with `filter`.
    pub fn map(&self, scene: &Frame, filter: &dyn AdaptationFilter) -> Result<Mapped, ModelError> {
        self.map_owned(scene.clone(), filter)
    }

    /// [`StaticOperator::map`] that turns the scene's own buffer into the display frame: one frame less in memory
    /// (and, in a fresh process, one frame less of page faults).
    pub fn map_owned(&self, mut scene: Frame, filter: &dyn AdaptationFilter) -> Result<Mapped, ModelError> {
        self.validate()?;
        // The display stage's key is the scene's, before the veil: the veil is light the display cannot show, not a
        // change of the scene's level (docs/model.md §13).
        let key = self.picture_key(&scene);
        // The display's gain follows the eye's adaptation to the scene as it is; the veil then adapts the eye.
        self.veil_adapted_in_place(&mut scene, &key);
        let (photopic, scotopic) = local::luminance_planes(&scene);
        let kernel = self.kernel(scene.width(), scene.height());
        let adaptation = local::adaptation_maps(&photopic, &scotopic, &kernel, filter);
        drop((photopic, scotopic));
        let mut display = scene;
        self.respond_in_place(&mut display, &adaptation, &key);
        self.resolve_in_place(&mut display, &adaptation.cone);
        Ok(Mapped { display, adaptation })
    }

    /// With `glare` on, the veil of that eye at this field of view that the display cannot show added to the scene
    /// (cd/m²) in place, for a display whose gain (cd/m² shown per cd/m²) at each pixel is `gain`
    /// ([`StaticOperator::display_gain`], [`glare::apply`]); without it, nothing.
    pub fn veil_in_place(&self, scene: &mut Frame, gain: &Plane) {
        if let Some(g) = &self.glare {
            let shown = glare::Shown { gain, peak: self.display.peak };
            glare::apply(scene, g, self.fov.pixels_per_degree(scene.width()), shown);
        }
    }

    /// With `glare` on, [`StaticOperator::veil_in_place`] for an eye adapted to `scene` as it is, at
    /// [`StaticOperator::scene_gain`]: the static operator's eye, and the eye that has long seen the scene before a
    /// change ([`crate::Adapter::pre_adapt`]); without it, nothing (the gain is not computed).
    pub fn veil_adapted_in_place(&self, scene: &mut Frame, key: &display::PictureKey) {
        if self.glare.is_some() {
            let gain = self.scene_gain(scene, key);
            self.veil_in_place(scene, &gain);
        }
    }

    /// The display's gain at each pixel of a `w` × `h` frame, for [`glare::apply`]: `sigma_disp / sigma_cone`
    /// (Eq. 4, 12), the display luminance that the cones' path gives 1 cd/m² of scene, at the scale the model adapts
    /// over: `ln sigma_cone` of each pixel (`ln_sigma(i)`) averaged over blocks of `sigma_s` pixels (Eq. 8) and read
    /// bilinearly between the blocks' centres. Not per pixel: the bilateral filter's `I_A` follows texture above its
    /// 15% range, and a veil added to a textured region is seen at the region's gain. The rods' path has the same
    /// exponent, so the gain's ratio between two regions, all [`glare::apply`] uses below the peak, is the rods' too
    /// where both are scotopic. With a display stage (`key`, docs/model.md §13) the gain is the stage's too, for a
    /// region shown at its own adaptation luminance (`I_A` from `sigma_cone`, the inverse of Eq. 4).
    pub fn display_gain(
        &self,
        w: usize,
        h: usize,
        key: &display::PictureKey,
        ln_sigma: impl Fn(usize) -> f32 + Sync,
    ) -> Plane {
        let b = (self.kernel(w, h).sigma_s.round() as usize).max(1);
        let (bw, bh) = (w.div_ceil(b), h.div_ceil(b));
        // The blocks' mean of ln sigma, a row of blocks at a time.
        let mut blocks = vec![0.0f32; bw * bh];
        schedule::for_each_row(&mut blocks, bw, |j, row| {
            let ys = j * b..((j + 1) * b).min(h);
            for y in ys.clone() {
                for (i, o) in row.iter_mut().enumerate() {
                    *o += (y * w + i * b..y * w + ((i + 1) * b).min(w)).map(&ln_sigma).sum::<f32>();
                }
            }
            for (i, o) in row.iter_mut().enumerate() {
                *o /= (ys.len() * (((i + 1) * b).min(w) - i * b)) as f32;
            }
        });
        let (sigma_disp, key, cone) = (self.display.sigma(), *key, self.cone);
        let ln_beta = cone.beta.ln();
        let staged = move |ln_s: f32| {
            let g = sigma_disp * fastmath::exp(-ln_s);
            let base = g * fastmath::exp((ln_s - ln_beta) / cone.alpha);
            g * display::stage_gain(base, base, &key)
        };
        // Block centres at (i + 0.5) b - 0.5 pixels; clamped beyond the outer centres.
        let at = |p: usize, n: usize| {
            let t = ((p as f32 + 0.5) / b as f32 - 0.5).clamp(0.0, (n - 1) as f32);
            let i = (t as usize).min(n - 1);
            (i, (i + 1).min(n - 1), t - i as f32)
        };
        let columns: Vec<(usize, usize, f32)> = (0..w).map(|x| at(x, bw)).collect();
        let mut gain = vec![0.0f32; w * h];
        schedule::for_each_row(&mut gain, w, |y, row| {
            let (j0, j1, ty) = at(y, bh);
            let line: Vec<f32> =
                (0..bw).map(|i| blocks[j0 * bw + i] + ty * (blocks[j1 * bw + i] - blocks[j0 * bw + i])).collect();
            for (g, &(i0, i1, tx)) in row.iter_mut().zip(&columns) {
                *g = staged(line[i0] + tx * (line[i1] - line[i0]));
            }
        });
        Plane::new(w, h, gain).expect("the frame's size")
    }

    /// [`StaticOperator::display_gain`] for an eye adapted to `scene`: `ln sigma_cone` of each pixel's own luminance
    /// (Eq. 4), averaged as the model adapts.
    pub fn scene_gain(&self, scene: &Frame, key: &display::PictureKey) -> Plane {
        let (cone, pixels) = (self.cone, scene.pixels());
        let (ln_beta, floor) = (cone.beta.ln(), local::LUMINANCE_FLOOR);
        self.display_gain(scene.width(), scene.height(), key, move |i| {
            ln_beta + cone.alpha * fastmath::ln(colour::photopic(pixels[i]).max(floor))
        })
    }

    /// How a frame whose scene has `key` ([`StaticOperator::picture_key`]) is shown: `sigma_disp`, the rods' colour
    /// and the key, for [`display::FrameDisplay::pixel`].
    pub fn frame_display(&self, key: &display::PictureKey) -> display::FrameDisplay {
        display::FrameDisplay { sigma_disp: self.display.sigma(), rod_rgb: self.rod_colour(), key: *key }
    }

    /// The colour of the rods' light (linear RGB of luminance 1): blue with `blue_shift` ([`blueshift::rod_rgb`]),
    /// else achromatic, `[1, 1, 1]`, as in the paper.
    pub fn rod_colour(&self) -> [f32; 3] {
        if self.blue_shift {
            blueshift::rod_rgb()
        } else {
            [1.0; 3]
        }
    }

    /// With `acuity` on, a display frame (cd/m²) blurred in place to the acuity of each pixel's photopic adaptation
    /// luminance `l_a` (cd/m² of the scene) at this field of view ([`acuity::apply`]); without it, nothing.
    pub fn resolve_in_place(&self, display: &mut Frame, l_a: &Plane) {
        if self.acuity {
            acuity::apply(display, l_a, self.fov.pixels_per_degree(display.width()));
        }
    }

    /// Eq. (4) and (11) at one pixel: `[sigma_cone, sigma_rod, mes]` for the adaptation luminances of cones and rods
    /// (cd/m²). One logarithm per receptor serves both equations ([`fastmath`], errors stated there).
    #[inline(always)] // inlined, the per-pixel loops around it vectorize
    pub fn adapted(&self, ia_cone: f32, ia_rod: f32) -> [f32; 3] {
        self.adapted_ln(fastmath::ln(ia_cone), fastmath::ln(ia_rod))
    }

    /// [`StaticOperator::adapted`] from the natural logs of the adaptation luminances, for callers that need the
    /// logs too.
    #[inline(always)]
    pub fn adapted_ln(&self, ln_cone: f32, ln_rod: f32) -> [f32; 3] {
        [
            self.cone.half_saturation_ln(ln_cone),
            self.rod.half_saturation_ln(ln_rod),
            mesopic_factor_log10(ln_cone * std::f32::consts::LOG10_E),
        ]
    }

    /// The display stage's constants for `scene` (cd/m²; docs/model.md §13): the scene's key, the log-averages of
    /// its photopic and scotopic luminance over the pixels that have light, and its highlights (the brightest 1.5%,
    /// for [`display::Stage::Anchored`]), each shown by the paper's chain (Eq. 4, 11-13) as a uniform field to an
    /// eye adapted to it.
    pub fn picture_key(&self, scene: &Frame) -> display::PictureKey {
        if self.display.stage == display::Stage::Paper {
            return display::PictureKey::PAPER;
        }
        let floor = local::LUMINANCE_FLOOR;
        let anchored = self.display.stage == display::Stage::Anchored;
        // Sums (and histograms) per fixed chunk in parallel, then over the chunks in order: the same for any thread
        // count.
        let chunks = schedule::chunk_folds(scene.pixels(), |chunk| {
            let mut light = SceneLight::new(anchored);
            for &p in chunk {
                let y = colour::photopic(p);
                if y > 0.0 {
                    let ln_y = fastmath::ln(y.max(floor));
                    light.add(ln_y, fastmath::ln(colour::scotopic(p).max(floor)));
                }
            }
            light
        });
        let light = chunks.into_iter().fold(SceneLight::new(anchored), SceneLight::merge);
        let (key_cone, key_rod) = light.key(floor);
        let shown = |cone: f32, rod: f32| {
            let [sigma_cone, sigma_rod, mes] = self.adapted(cone, rod);
            display::paper_base(cone, rod, sigma_cone, sigma_rod, mes, self.display.sigma())
        };
        let paper = shown(key_cone, key_rod);
        let paper_high = light.highlight().map_or(paper, |h| {
            let high_cone = h.max(key_cone);
            shown(high_cone, key_rod * high_cone / key_cone)
        });
        self.display.key(paper, paper_high)
    }

    /// Eq. (4), (5), (11), (12), (13) and the display stage for every pixel, given the adaptation maps and the
    /// scene's key ([`StaticOperator::picture_key`]): the scene (cd/m²) becomes display luminance (cd/m²) in place.
    pub fn respond_in_place(&self, frame: &mut Frame, adaptation: &AdaptationMaps, key: &display::PictureKey) {
        let shown = self.frame_display(key);
        let (cone, rod) = (adaptation.cone.values(), adaptation.rod.values());
        let (w, op) = (frame.width(), *self);
        // `move`: the constants are the closure's own copies, kept in registers (loads through a captured reference
        // are repeated after every store to the frame).
        schedule::for_each_row(frame.pixels_mut(), w, move |y, row| {
            let at = y * w..(y + 1) * w;
            for (p, (&ia_cone, &ia_rod)) in row.iter_mut().zip(cone[at.clone()].iter().zip(&rod[at])) {
                let [sigma_cone, sigma_rod, mes] = op.adapted(ia_cone, ia_rod);
                *p = shown.pixel(*p, colour::scotopic(*p), [ia_cone, ia_rod], [sigma_cone, sigma_rod], mes);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::{BilateralGrid, Exact};

    #[test]
    fn uniform_photopic_scene_by_hand() {
        // A uniform grey of 400 cd/m²: I_A = 400 (the filter of a constant is that constant), mes = 1. The printed
        // chain (--display paper, betas 5.83 / 2.0): sigma_cone = 400^0.69 * 5.83 = 363.994, sigma_disp = 74.317,
        // Y_out = 74.317 * 400 / 363.994 = 81.670. The display stage: its base is that 81.670, and so is the key's
        // (the scene is its own key), r = 1, 0.6 * 81.670 = 49.002, and 100 * 49.002 / 149.002 = 32.887.
        let scene = Frame::filled(16, 12, [400.0; 3]).unwrap();
        let paper =
            StaticOperator::for_display(DisplayViewer { stage: display::Stage::Paper, ..DisplayViewer::default() });
        for filter in [&Exact as &dyn AdaptationFilter, &BilateralGrid::forced()] {
            for (op, expected) in [(paper, 81.670), (StaticOperator::default(), 32.887)] {
                let m = op.map(&scene, filter).unwrap();
                for p in m.display.pixels() {
                    assert!((p[1] - expected).abs() < 0.01, "{}: {p:?} vs {expected}", filter.name());
                }
                assert!(m.adaptation.cone.values().iter().all(|v| (v - 400.0).abs() < 0.01));
            }
        }
    }

    #[test]
    fn uniform_fields_under_the_display_stage() {
        // Uniform grey fields from 1e-4 to 1e4 cd/m² (docs/model.md §13): display luminance strictly increasing, a
        // log-log slope of at least 0.2 in every decade from 1e-3 to 1e3 (no mesopic plateau), a 0.01 cd/m² field
        // at no more than 10% of the peak and a 1000 cd/m² field below the shoulder's knee.
        let op = StaticOperator::default();
        let shown = |l: f32| {
            let m = op.map(&Frame::filled(8, 8, [l; 3]).unwrap(), &Exact).unwrap();
            colour::photopic(m.display.pixels()[27])
        };
        let fields: Vec<(f32, f32)> = (-8..=8).map(|k| 10f32.powf(k as f32 / 2.0)).map(|l| (l, shown(l))).collect();
        for w in fields.windows(2) {
            assert!(w[1].1 > w[0].1, "not increasing: {:?}", w);
        }
        for e in -3..3 {
            let (lo, hi) = (shown(10f32.powi(e)), shown(10f32.powi(e + 1)));
            let slope = (hi / lo).log10();
            assert!(slope >= 0.2, "slope {slope} from 1e{e} to 1e{}", e + 1);
        }
        assert!(shown(0.01) <= 0.1 * op.display.peak, "0.01 cd/m²: {}", shown(0.01));
        assert!(shown(1000.0) < op.display.knee * op.display.peak, "1000 cd/m²: {}", shown(1000.0));
        // A brighter scene still shows brighter: daylight above an interior, not normalized away.
        assert!(shown(5000.0) > 1.3 * shown(100.0));
    }

    #[test]
    fn the_display_stage_keeps_local_detail_and_darkens_the_dark_region() {
        // Two halves, 1 and 1000 cd/m², each with a 10% texture. The dark half shows darker against the bright one
        // than in the printed chain, with its texture as the printed chain gives it.
        let (w, h) = (64, 16);
        let pixels = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let l = if x < w / 2 { 1.0 } else { 1000.0 } * (1.0 + 0.1 * ((x + y) % 2) as f32);
                [l; 3]
            })
            .collect();
        let scene = Frame::new(w, h, pixels).unwrap();
        let paper =
            StaticOperator::for_display(DisplayViewer { stage: display::Stage::Paper, ..DisplayViewer::default() });
        let y = |op: &StaticOperator| -> Vec<f32> {
            op.map(&scene, &Exact).unwrap().display.pixels().iter().map(|&p| colour::photopic(p)).collect()
        };
        let (a, p) = (y(&StaticOperator::default()), y(&paper));
        let at = |v: &[f32], x: usize, y: usize| v[y * w + x];
        let ratio = |v: &[f32], x0: usize| at(v, x0 + 1, 8) / at(v, x0, 8);
        // The dark half, far below the saturation: Y / I_A is kept exactly; I_A itself follows part of a 10% texture
        // (the range kernel's sigma_g is 15%), and that part is base, which the stage expands: within 3% here.
        assert!((ratio(&a, 8) / ratio(&p, 8) - 1.0).abs() < 3e-2, "dark: {} vs {}", ratio(&a, 8), ratio(&p, 8));
        // The bright half, near the display's peak: the saturation X W / (X + W) presses the texture, in order.
        assert!(ratio(&a, 48) > 1.0 && ratio(&a, 48) < ratio(&p, 48), "bright: {} vs {}", ratio(&a, 48), ratio(&p, 48));
        let contrast = |v: &[f32]| at(v, 48, 8) / at(v, 8, 8);
        assert!(contrast(&a) > 3.0 * contrast(&p), "{} vs {}", contrast(&a), contrast(&p));
    }

    /// A textured scene at a log-average of `level` cd/m²: 96% of it in a 30% texture around 1, 4% (its
    /// highlights) 30 times brighter, in blocks of 8x8 so that each is a region of its own to the filter.
    fn textured_scene(level: f32) -> Frame {
        let (w, h) = (80, 80);
        let pixels: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let block = (x / 8) + 10 * (y / 8);
                let l = if block % 25 == 7 { 30.0 } else { 1.0 + 0.3 * ((block * 7) % 5) as f32 / 4.0 };
                [l; 3]
            })
            .collect();
        let frame = Frame::new(w, h, pixels).unwrap();
        let log_average = (frame.pixels().iter().map(|p| p[1].ln()).sum::<f32>() / (w * h) as f32).exp();
        let scale = level / log_average;
        Frame::new(w, h, frame.pixels().iter().map(|p| p.map(|c| c * scale)).collect()).unwrap()
    }

    #[test]
    fn the_anchored_stage_keeps_daylight_below_the_knee_and_leaves_dim_scenes_alone() {
        // docs/model.md §13, "Daylight": at a log-average of 5000 cd/m² the adapted stage shows this scene's texture
        // near the knee and its highlights above it; anchored, only the brightest 1.5% (here none of the texture)
        // lies above the knee, and the texture still shows brighter than the same scene at 10 cd/m².
        let anchored =
            StaticOperator::for_display(DisplayViewer { stage: display::Stage::Anchored, ..DisplayViewer::default() });
        let adapted = StaticOperator::default();
        let above_knee = |op: &StaticOperator, scene: &Frame| {
            let knee = op.display.knee * op.display.peak;
            let m = op.map(scene, &Exact).unwrap();
            m.display.pixels().iter().filter(|p| colour::photopic(**p) > knee).count() as f32 / 6400.0
        };
        let mean = |op: &StaticOperator, scene: &Frame| {
            op.map(scene, &Exact).unwrap().display.pixels().iter().map(|p| colour::photopic(*p)).sum::<f32>() / 6400.0
        };
        let day = textured_scene(5000.0);
        assert!(above_knee(&adapted, &day) > 0.03, "adapted: {}", above_knee(&adapted, &day));
        assert!(above_knee(&anchored, &day) < 0.015, "anchored: {}", above_knee(&anchored, &day));
        assert!(mean(&anchored, &day) < mean(&adapted, &day));
        // Dim scenes, whose highlights show below the knee anyway, are left exactly as the adapted stage shows them
        // (this one's highlights, 30 times its texture, reach the knee from about 0.1 cd/m²).
        let same = |scene: &Frame| {
            let (a, b) = (anchored.map(scene, &Exact).unwrap(), adapted.map(scene, &Exact).unwrap());
            a.display.pixels().iter().zip(b.display.pixels()).filter(|(p, q)| p != q).count()
        };
        for level in [1e-3, 0.01] {
            assert_eq!(same(&textured_scene(level)), 0, "{level} cd/m²");
        }
        // Once anchored a picture keeps its lightness, as the highest-luminance rule says: the same scene at 10 and
        // at 5000 cd/m² shows alike (measured: mean 8.67 and 8.64 cd/m²; the adapted stage 14.7 and 50.6), within
        // the highlights' histogram bin (3%), never darker beyond it.
        let indoors = mean(&anchored, &textured_scene(10.0));
        assert!((mean(&anchored, &day) / indoors - 1.0).abs() < 0.03, "{} vs {indoors}", mean(&anchored, &day));
        // A uniform field is its own highlight: the curve of `uniform_fields_under_the_display_stage` is kept.
        for l in [1e-3, 1.0, 1e3, 1e4] {
            assert_eq!(same(&Frame::filled(8, 8, [l; 3]).unwrap()), 0, "{l} cd/m²");
        }
    }

    #[test]
    fn adapted_matches_eq_4_and_11() {
        // 1e-6 to 1e8 cd/m² (the fast logarithm and exponential against the standard library's), rods 0.4 of it.
        let op = StaticOperator::default();
        for k in 0..1001 {
            let i = 10f32.powf(-6.0 + 14.0 * k as f32 / 1000.0);
            let [sigma_cone, sigma_rod, mes] = op.adapted(i, 0.4 * i);
            let (cone, rod) = (op.cone.half_saturation(i), op.rod.half_saturation(0.4 * i));
            assert!((sigma_cone / cone - 1.0).abs() < 1e-5, "{i}: {sigma_cone} vs {cone}");
            assert!((sigma_rod / rod - 1.0).abs() < 1e-5, "{i}: {sigma_rod} vs {rod}");
            assert!((mes - crate::mesopic::mesopic_factor(i)).abs() < 1e-5, "{i}: mes {mes}");
        }
    }

    #[test]
    fn dark_scene_loses_colour_and_bright_keeps_it() {
        let saturation = |p: [f32; 3]| {
            let (mx, mn) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
            (mx - mn) / mx
        };
        let colour = [0.6, 0.3, 0.1];
        let at = |l: f32| {
            let scene = Frame::filled(8, 8, colour.map(|c| c * l)).unwrap();
            let m = StaticOperator::default().map(&scene, &Exact).unwrap();
            saturation(m.display.pixels()[27])
        };
        let (night, day) = (at(0.001), at(1000.0));
        assert!(day > 0.8, "bright scene keeps its colour: {day}");
        assert!(night < 0.05, "night scene is grey: {night}");
        assert!(at(0.3) < day && at(0.3) > night, "mesopic lies between");
    }

    #[test]
    fn a_sub_pixel_sigma_s_maps_each_pixel_by_its_own_luminance() {
        // fuzz/cli: --sigma-s-px 1.8e-43 gave NaN in the exact filter and an overflow in the grid's layout.
        let scene = Frame::new(2, 1, vec![[1.0; 3], [1000.0; 3]]).unwrap();
        let own = local::luminance_planes(&scene).0;
        for px in [1.8e-43, 1e-20, 0.1] {
            let op = StaticOperator { sigma_s: SpatialSigma::Pixels(px), ..Default::default() };
            assert_eq!(op.kernel(2, 1).sigma_s, crate::local::MIN_SIGMA_S_PX);
            assert_eq!(op.map(&scene, &Exact).unwrap().adaptation.cone, own, "{px} px, exact");
            // The grid's trilinear read-back: within rounding of the pixel's own value.
            let cone = op.map(&scene, &BilateralGrid::forced()).unwrap().adaptation.cone;
            for (g, o) in cone.values().iter().zip(own.values()) {
                assert!((g / o - 1.0).abs() < 1e-6, "{px} px, grid: {g} vs {o}");
            }
        }
    }

    #[test]
    fn a_sigma_s_wider_than_the_image_is_a_plain_range_filter() {
        // fuzz/cli: --sigma-s-px 3.4e38 --filter exact overflowed the capacity of the spatial weight table.
        let scene = Frame::new(3, 2, (0..6).map(|i| [1.0 + 0.01 * i as f32; 3]).collect()).unwrap();
        let with = |px: f32| StaticOperator { sigma_s: SpatialSigma::Pixels(px), ..Default::default() };
        let wide = with(1e6).map(&scene, &Exact).unwrap();
        assert_eq!(with(3.4e38).map(&scene, &Exact).unwrap(), wide);
        let cone = |m: &Mapped| m.adaptation.cone.values().to_vec();
        let grid = with(3.4e38).map(&scene, &BilateralGrid::forced()).unwrap();
        for (g, e) in cone(&grid).iter().zip(cone(&wide)) {
            assert!((g / e - 1.0).abs() < 5e-3, "grid {g} vs exact {e}");
        }
    }

    #[test]
    fn sigma_g_below_a_thousandth_is_refused() {
        // fuzz/cli: --sigma-g 1e-45 overflowed the grid's range cell count; 1e-6 would loop for ever.
        let scene = Frame::new(2, 1, vec![[1.0; 3], [1.001; 3]]).unwrap();
        for sigma_g in [1e-45, 1e-6, 9.9e-4] {
            let op = StaticOperator { sigma_g_relative: sigma_g, ..Default::default() };
            assert!(op.map(&scene, &BilateralGrid::forced()).is_err(), "{sigma_g}");
        }
        let op = StaticOperator { sigma_g_relative: crate::local::MIN_SIGMA_G_RELATIVE, ..Default::default() };
        for filter in [&Exact as &dyn AdaptationFilter, &BilateralGrid::forced()] {
            let m = op.map(&scene, filter).unwrap();
            assert!(m.display.pixels().iter().flatten().all(|v| v.is_finite()), "{}", filter.name());
        }
    }

    #[test]
    fn acuity_leaves_a_daylight_scene_unchanged() {
        // A textured 256 × 64 scene between 200 and 2000 cd/m² over 4° (64 px/°, Nyquist 32 cycles/°): R(200) = 47.7
        // cycles/° lies above the pixels' Nyquist frequency everywhere, so the 8-bit output may differ by at most one
        // step at the 99th percentile.
        let (w, h) = (256, 64);
        let pixels = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                let l = 200.0 * 10f32.powf(0.5 + 0.5 * (x * 1.7).sin() * (y * 0.9).cos());
                [l, 0.9 * l, 0.8 * l]
            })
            .collect();
        let scene = Frame::new(w, h, pixels).unwrap();
        let fov = FieldOfView { degrees: 4.0 };
        let plain = StaticOperator { fov, ..Default::default() };
        let sharp = StaticOperator { acuity: true, ..plain };
        let codes = |op: &StaticOperator| -> Vec<i32> {
            let m = op.map(&scene, &Exact).unwrap();
            m.display.pixels().iter().flat_map(|&p| op.display.to_sdr(p)).map(|c| (c * 255.0).round() as i32).collect()
        };
        let mut steps: Vec<i32> = codes(&plain).iter().zip(codes(&sharp)).map(|(a, b)| (a - b).abs()).collect();
        steps.sort_unstable();
        assert!(steps[steps.len() * 99 / 100] <= 1, "p99 {} steps", steps[steps.len() * 99 / 100]);
    }

    #[test]
    fn acuity_blurs_a_night_scene() {
        // The same kind of fine texture at 0.01 cd/m² (R = 5.3 cycles/°, a tenth of the pixels' 32): the output's
        // spread falls.
        let (w, h) = (256, 64);
        let pixels = (0..w * h).map(|i| [0.01 * (1.0 + 0.5 * (std::f32::consts::PI * (i % w) as f32 / 2.0).cos()); 3]);
        let scene = Frame::new(w, h, pixels.collect()).unwrap();
        let plain = StaticOperator { fov: FieldOfView { degrees: 4.0 }, ..Default::default() };
        let spread = |op: StaticOperator| {
            let m = op.map(&scene, &Exact).unwrap();
            let row = &m.display.pixels()[32 * w + 64..32 * w + 192];
            let (lo, hi) = row.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p[1]), hi.max(p[1])));
            (hi - lo) / (hi + lo)
        };
        let (before, after) = (spread(plain), spread(StaticOperator { acuity: true, ..plain }));
        assert!(after < 0.1 * before, "{before} -> {after}");
    }

    #[test]
    fn glare_leaves_a_uniform_scene_as_it_is() {
        // The display keeps a uniform scene's (lack of) contrast: nothing to add.
        let scene = Frame::filled(90, 60, [3.0, 2.0, 1.0]).unwrap();
        let plain = StaticOperator::default().map(&scene, &Exact).unwrap().display;
        let op = StaticOperator { glare: Some(Glare { age: 80.0, pigment: 1.2 }), ..Default::default() };
        let veiled = op.map(&scene, &Exact).unwrap().display;
        for (a, b) in plain.pixels().iter().flatten().zip(veiled.pixels().iter().flatten()) {
            assert!((a / b - 1.0).abs() < 1e-5, "{a} vs {b}");
        }
    }

    #[test]
    fn glare_brightens_the_dark_surround_of_a_lamp() {
        // A 3 × 3 lamp of 10⁵ cd/m² in a 0.01 cd/m² room over 10°: the display cannot show it, so its veil brightens
        // the room beside it, more near it than far, and the far corner least.
        let (w, h) = (200, 120);
        let mut scene = Frame::filled(w, h, [0.01; 3]).unwrap();
        for (dx, dy) in (0..9).map(|k| (k % 3, k / 3)) {
            scene.pixels_mut()[(60 + dy) * w + 100 + dx] = [1e5; 3];
        }
        let plain = StaticOperator { fov: FieldOfView { degrees: 10.0 }, ..Default::default() };
        let veiled = StaticOperator { glare: Some(Glare::default()), ..plain };
        let (a, b) = (plain.map(&scene, &Exact).unwrap().display, veiled.map(&scene, &Exact).unwrap().display);
        let gain = |x: usize, y: usize| b.pixels()[y * w + x][1] / a.pixels()[y * w + x][1];
        let (near, far) = (gain(110, 61), gain(180, 61));
        assert!(near > 1.5, "beside the lamp: {near}");
        assert!(near > far && far > 1.0, "near {near}, far {far}");
    }

    #[test]
    fn blue_shift_draws_a_scotopic_grey_at_the_blue() {
        // 10⁻⁴ cd/m² of grey: mes = 0, all of the output is the rods', at CIE (0.25, 0.25).
        let scene = Frame::filled(8, 8, [1e-4; 3]).unwrap();
        let op = StaticOperator { blue_shift: true, ..Default::default() };
        let out = op.map(&scene, &Exact).unwrap().display.pixels()[27];
        let xyz = colour::apply(&colour::XYZ_FROM_WORKING, out);
        let sum = xyz[0] + xyz[1] + xyz[2];
        assert!((xyz[0] / sum - 0.25).abs() < 1e-4 && (xyz[1] / sum - 0.25).abs() < 1e-4, "{xyz:?}");
        // Its luminance is the achromatic rods'.
        let grey = StaticOperator::default().map(&scene, &Exact).unwrap().display.pixels()[27];
        assert!((xyz[1] / colour::photopic(grey) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn blue_shift_leaves_a_photopic_scene_bit_for_bit() {
        let scene =
            Frame::new(16, 8, (0..128).map(|i| [50.0 + i as f32, 40.0, 30.0 + (i % 5) as f32]).collect()).unwrap();
        let plain = StaticOperator::default().map(&scene, &Exact).unwrap();
        assert!(plain.adaptation.cone.values().iter().all(|&l| crate::mesopic::mesopic_factor(l) == 1.0));
        let shifted = StaticOperator { blue_shift: true, ..Default::default() }.map(&scene, &Exact).unwrap();
        assert_eq!(plain.display, shifted.display);
        // Off by default: the default operator is the paper's, tinted with [1, 1, 1] bit for bit.
        assert!(!StaticOperator::default().blue_shift && StaticOperator::default().glare.is_none());
    }

    #[test]
    fn invalid_parameters_are_errors() {
        let scene = Frame::filled(2, 2, [1.0; 3]).unwrap();
        let mut op = StaticOperator::default();
        op.display.adaptation = -1.0;
        assert!(op.map(&scene, &Exact).is_err());
        let op = StaticOperator { sigma_s: SpatialSigma::Pixels(0.0), ..Default::default() };
        assert!(op.map(&scene, &Exact).is_err());
        let op = StaticOperator { fov: FieldOfView { degrees: 0.0 }, ..Default::default() };
        assert!(op.map(&scene, &Exact).is_err());
        let op = StaticOperator { glare: Some(Glare { age: -3.0, pigment: 0.5 }), ..Default::default() };
        assert!(op.map(&scene, &Exact).is_err());
    }
}
