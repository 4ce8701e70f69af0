//! Command-line arguments (clap derive), turned into typed library parameters in one place.

use clap::{Args, Parser, Subcommand, ValueEnum};
use eyeadapt_model::calibration::UserCalibration;
use eyeadapt_model::display::{
    DisplayViewer, HdrDisplay, Highlights, Stage, DEFAULT_ADAPTATION, DEFAULT_HDR_ADAPTATION, DEFAULT_HDR_PEAK,
    DEFAULT_KNEE, DEFAULT_PEAK,
};
use eyeadapt_model::filter::{AdaptationFilter, BilateralGrid, Exact};
use eyeadapt_model::fov::{FieldOfView, DEFAULT_FOV_DEGREES};
use eyeadapt_model::glare::{Glare, DEFAULT_AGE, DEFAULT_PIGMENT};
use eyeadapt_model::local::{SpatialSigma, SIGMA_G_RELATIVE, SIGMA_S_RELATIVE};
use eyeadapt_model::temporal::TimeCourse;
use eyeadapt_model::StaticOperator;
use std::path::PathBuf;

const EXAMPLES: &str = "\
Examples:
  eyeadapt map examples/desk.exr -o desk.png
  eyeadapt map photos/*.hdr --out-dir mapped --format png16
  eyeadapt map night.exr -o night.jpg --scene-luminance 0.05 --quality 92
  eyeadapt map examples/desk.exr -o desk-hdr.png --hdr pq
  eyeadapt map scene.hdr -o scene.png --filter exact --save-adaptation adaptation.exr
  eyeadapt info photos/*.exr --json
  eyeadapt sequence frames/ -o walk.mp4 --fps 24 --start-adapted-to 1000

Existing outputs are kept unless --overwrite is given; an output that would overwrite an input is always refused.\nExit codes: 0 all files done, 1 some files failed, 2 usage error (nothing written), 130 interrupted.";

/// Show an HDR scene as a locally adapted human eye would see it (Ledda, Santos and Chalmers 2004).
#[derive(Parser, Debug)]
#[command(name = "eyeadapt", version, about, after_help = EXAMPLES)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Worker threads (default: all cores). The output is identical for any number.
    #[arg(long, global = true, value_name = "N", allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Print what was done: calibration, filter, timings, clipped pixels.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    /// Replace outputs that exist already (without it, nothing is written if any output exists). Inputs are never
    /// overwritten.
    #[arg(long, global = true)]
    pub overwrite: bool,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Tone-map HDR files to display images with the static local eye-adaptation model.
    Map(MapArgs),
    /// Describe HDR files: size, channels, calibration, luminance statistics.
    Info(InfoArgs),
    /// Map a frame sequence with adaptation over time, to images or a video.
    Sequence(SequenceArgs),
    /// Show how a scene looks at given times after the light changes (dark or light adaptation).
    Simulate(SimulateArgs),
    /// Reproduce the paper's validation: the dark-adaptation threshold experiment, and the time-course curves.
    #[command(subcommand)]
    Validate(ValidateCommand),
    /// Look at HDR files in the browser: the model's picture live as its options change (a local web server).
    View(ViewArgs),
}

/// `eyeadapt view`.
#[derive(Args, Debug)]
pub struct ViewArgs {
    /// HDR files to show; the page asks for them by their place in this list, never by a path.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Port to listen on, on 127.0.0.1 only (0: a free port chosen by the system).
    #[arg(long, value_name = "P", default_value_t = 0)]
    pub port: u16,
    /// Do not open a browser (the URL is the first line on stdout either way).
    #[arg(long)]
    pub no_open: bool,
}

/// `--time-course`.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeCourseArg {
    /// Eq. 14-17 exactly as printed.
    Paper,
    /// Log-sigma interpolation fitted to the psychophysics (Hecht, Haig and Chase 1937; Baker 1949).
    Fitted,
}

impl TimeCourseArg {
    /// The library's value.
    pub fn course(self) -> TimeCourse {
        match self {
            Self::Paper => TimeCourse::Paper,
            Self::Fitted => TimeCourse::Fitted,
        }
    }
}

/// A duration argument: `90`, `1.5s`, `5m`, `1h`.
pub(crate) fn duration(text: &str) -> Result<f64, String> {
    crate::duration::parse(text)
}

/// A positive number argument.
fn positive(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{text}' is not a number > 0")),
    }
}

/// A list of times, s.
#[derive(Clone, Debug)]
pub struct Times(pub Vec<f64>);

fn times(text: &str) -> Result<Times, String> {
    crate::duration::parse_list(text).map(Times)
}

/// What the eye saw before: a file (calibrated by its own metadata) or a luminance in cd/m².
#[derive(Clone, Debug)]
pub enum Before {
    /// A uniform field of this luminance, cd/m².
    Luminance(f32),
    /// An HDR file.
    File(PathBuf),
}

/// `--before` and `--start-adapted-to`: a luminance if the text is a number, else a file.
pub(crate) fn before(text: &str) -> Result<Before, String> {
    match text.parse::<f32>() {
        Ok(l) if l.is_finite() && l > 0.0 => Ok(Before::Luminance(l)),
        Ok(_) => Err(format!("'{text}': a luminance must be > 0 cd/m²")),
        Err(_) => Ok(Before::File(PathBuf::from(text))),
    }
}

/// `eyeadapt sequence`.
#[derive(Args, Debug)]
pub struct SequenceArgs {
    /// Frames: files in order, one folder (its files sorted by name), or a printf pattern (`frame.%04d.exr`).
    #[command(flatten)]
    pub input: InputArgs,
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Output: a printf pattern of images (`out/frame.%04d.png`) or a video file (.mp4, .mkv, .mov; see --encoder).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Frames per second: frame i is seen at i / fps seconds.
    #[arg(long, value_parser = positive, allow_negative_numbers = true, default_value = "24")]
    pub fps: f64,
    /// What the eye was adapted to before the first frame: an HDR file or a luminance in cd/m² (default: the first
    /// frame itself).
    #[arg(long, value_name = "FILE|CD_M2", value_parser = before, allow_negative_numbers = true)]
    pub start_adapted_to: Option<Before>,
    /// How long the eye had been adapted to --start-adapted-to (sets the energy E of Eq. 16).
    #[arg(long, value_name = "DURATION", value_parser = duration, allow_hyphen_values = true, default_value = "5m")]
    pub pre_adaptation_time: f64,
    /// Time course of adaptation.
    #[arg(long, value_enum, default_value_t = TimeCourseArg::Paper)]
    pub time_course: TimeCourseArg,
    /// Bits per channel: 8 or 10 for video, 8 or 16 for PNG frames (default 8).
    #[arg(long, value_parser = ["8", "10", "16"])]
    pub depth: Option<String>,
    /// JPEG quality for .jpg frames, 1-100 (default 90; JPEG frames only).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=100), allow_negative_numbers = true)]
    pub quality: Option<u8>,
    /// Which encoder writes a video.
    #[arg(long, value_enum, default_value_t = EncoderArg::Auto)]
    pub encoder: EncoderArg,
    /// x264 preset of --encoder ffmpeg (slower presets give smaller files at the same quality, CRF 18; default
    /// veryfast). Giving one makes --encoder auto choose ffmpeg.
    #[arg(long, value_parser = X264_PRESETS)]
    pub preset: Option<String>,
}

/// `--encoder`: which encoder writes a video.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncoderArg {
    /// The embedded encoder, unless the request needs ffmpeg: --depth 10, a .mkv or .mov file, or --preset.
    Auto,
    /// OpenH264, built in: 8-bit H.264 in .mp4; needs nothing installed.
    Embedded,
    /// ffmpeg with x264 (needs ffmpeg on the PATH): 8- or 10-bit H.264 in .mp4, .mkv or .mov.
    Ffmpeg,
}

/// The presets of x264, fastest first.
pub const X264_PRESETS: [&str; 10] =
    ["ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow", "placebo"];

/// `eyeadapt simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// What the eye saw before the change: an HDR file or a luminance in cd/m² (e.g. 1000 for daylight).
    #[arg(long, value_name = "FILE|CD_M2", value_parser = before, allow_negative_numbers = true)]
    pub before: Before,
    /// How long the eye saw it.
    #[arg(long, value_name = "DURATION", value_parser = duration, allow_hyphen_values = true, default_value = "5m")]
    pub before_duration: f64,
    /// The scene after the change; --scale / --scene-luminance calibrate it (the --before file keeps its own).
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// Calibration of the scene.
    #[arg(long, value_name = "F", conflicts_with = "scene_luminance", allow_negative_numbers = true)]
    pub scale: Option<f32>,
    /// Scale the scene so that its log-average luminance is L cd/m².
    #[arg(long, value_name = "L", allow_negative_numbers = true)]
    pub scene_luminance: Option<f32>,
    /// What to read of the scene and of a `--before` file, and the size limit (as for `map`).
    #[command(flatten)]
    pub select: SelectArgs,
    /// Times after the change to render.
    #[arg(long, value_name = "LIST", value_parser = times, allow_hyphen_values = true, default_value = "1s,3s,6s,12s,1m,2m,4m,16m")]
    pub at: Times,
    /// Folder for the frames (created if missing), named by their time alone: t0001.000s.png, t0003.000s.png, ...
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Also write a contact sheet of the frames with their times: .png or .jpg.
    #[arg(long, value_name = "FILE")]
    pub contact_sheet: Option<PathBuf>,
    /// Also write a time-lapse video (.mp4, .mkv or .mov; see --encoder) from the change to --duration.
    #[arg(long, value_name = "FILE")]
    pub video: Option<PathBuf>,
    /// Which encoder writes the video (auto: the embedded one, ffmpeg for .mkv or .mov).
    #[arg(long, value_enum, default_value_t = EncoderArg::Auto)]
    pub encoder: EncoderArg,
    /// Length of the time-lapse, scene time.
    #[arg(long, value_name = "DURATION", value_parser = duration, allow_hyphen_values = true, default_value = "40m")]
    pub duration: f64,
    /// Scene seconds per video second.
    #[arg(long, value_parser = positive, allow_negative_numbers = true, default_value = "60")]
    pub speedup: f64,
    /// Frames per second of the time-lapse.
    #[arg(long, value_parser = positive, allow_negative_numbers = true, default_value = "30")]
    pub fps: f64,
    /// Time course of adaptation.
    #[arg(long, value_enum, default_value_t = TimeCourseArg::Paper)]
    pub time_course: TimeCourseArg,
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `eyeadapt validate`.
#[derive(Subcommand, Debug)]
pub enum ValidateCommand {
    /// The dark-adaptation threshold experiment (section 6.1): tvi.csv, tvi.svg, tvi.png.
    Tvi(ValidateArgs),
    /// The time-course curves f(t) of Eq. 14-15 for several E, both time courses: curves_dark/light.svg/.png.
    Curves(ValidateArgs),
    /// The light-adaptation threshold experiment (Fig. 8, Baker 1949): light.csv, light.svg, light.png.
    Light(ValidateArgs),
}

/// Arguments of `validate`.
#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// Output folder (created if missing).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Display adaptation level L_da, cd/m² (the JND is 1% of it).
    #[arg(long, value_name = "CD_M2", default_value_t = DEFAULT_ADAPTATION, allow_negative_numbers = true)]
    pub display_adaptation: f32,
}

/// How input files are read and calibrated.
#[derive(Args, Debug, Clone)]
pub struct InputArgs {
    /// Input files: Radiance .hdr/.pic, OpenEXR .exr, PFM, float TIFF (16/32/64-bit).
    #[arg(required = true, value_name = "IN")]
    pub inputs: Vec<PathBuf>,
    /// cd/m² per unit of the file (overrides file metadata).
    #[arg(long, value_name = "F", conflicts_with = "scene_luminance", allow_negative_numbers = true)]
    pub scale: Option<f32>,
    /// Scale so that the scene's log-average luminance is L cd/m² (overrides file metadata).
    #[arg(long, value_name = "L", allow_negative_numbers = true)]
    pub scene_luminance: Option<f32>,
    /// What to read of each file, and the size limit.
    #[command(flatten)]
    pub select: SelectArgs,
}

/// What to read of a file (an OpenEXR part, view, layer and window) and the largest image accepted: `map`'s,
/// `sequence`'s, `info`'s and `simulate`'s (for its scene and a `--before` file).
#[derive(Args, Debug, Clone)]
pub struct SelectArgs {
    /// OpenEXR: the part to read, by name (default: the first part with RGB or Y channels).
    #[arg(long, value_name = "NAME")]
    pub part: Option<String>,
    /// OpenEXR: the view to read, by name, in multi-view files (single-part `multiView` or parts with a `view`
    /// attribute; default: the default view, the first of `multiView`, or the view of the part read).
    #[arg(long, value_name = "NAME")]
    pub view: Option<String>,
    /// OpenEXR: the layer to read, by name (`ViewLayer.Combined`) or its last part alone (`Combined`, `AO`)
    /// [default: the unprefixed R,G,B, else the renderer's beauty pass (Combined, beauty, rgba, main), else the
    /// first layer with R,G,B; `info` lists the layers].
    #[arg(long, value_name = "NAME")]
    pub layer: Option<String>,
    /// OpenEXR: cover the display window (outside the data window is black) or the data window only [default:
    /// display; `info`'s statistics cover the data window unless `--crop display` is given].
    #[arg(long, value_enum)]
    pub crop: Option<CropArg>,
    /// Largest image accepted, in samples (width x height x channels), checked against the header before anything
    /// is allocated.
    #[arg(long, value_name = "N", default_value_t = eyeadapt_io::DEFAULT_MAX_SAMPLES, allow_negative_numbers = true)]
    pub max_pixels: u64,
}

impl Default for SelectArgs {
    fn default() -> Self {
        Self { part: None, view: None, layer: None, crop: None, max_pixels: eyeadapt_io::DEFAULT_MAX_SAMPLES }
    }
}

impl SelectArgs {
    /// Reader options.
    pub fn read_options(&self) -> eyeadapt_io::ReadOptions {
        eyeadapt_io::ReadOptions {
            part: self.part.clone(),
            view: self.view.clone(),
            layer: self.layer.clone(),
            crop: match self.crop {
                None | Some(CropArg::Display) => eyeadapt_io::Crop::Display,
                Some(CropArg::Data) => eyeadapt_io::Crop::Data,
            },
            limits: eyeadapt_io::Limits { max_samples: self.max_pixels },
        }
    }
}

impl InputArgs {
    /// One file with this calibration and the defaults for the rest.
    pub fn single(path: &std::path::Path, scale: Option<f32>, scene_luminance: Option<f32>) -> Self {
        Self { inputs: vec![path.to_owned()], scale, scene_luminance, select: SelectArgs::default() }
    }

    /// The user's calibration, checked as the library checks it: a usage error before any file is read.
    pub fn checked_calibration(&self) -> Result<UserCalibration, crate::usage::Usage> {
        let c = self.calibration();
        c.validate().map_err(|e| crate::usage::Usage(e.to_string()))?;
        Ok(c)
    }

    /// The user's calibration.
    pub fn calibration(&self) -> UserCalibration {
        match (self.scale, self.scene_luminance) {
            (Some(s), _) => UserCalibration::Scale(s),
            (None, Some(l)) => UserCalibration::SceneLuminance(l),
            (None, None) => UserCalibration::None,
        }
    }

    /// Reader options.
    pub fn read_options(&self) -> eyeadapt_io::ReadOptions {
        self.select.read_options()
    }
}

/// `--crop`.
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum CropArg {
    /// The display window.
    Display,
    /// The data window.
    Data,
}

/// `--filter`.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterArg {
    /// Bilateral grid, O(N): for real use.
    Fast,
    /// Brute-force Eq. 8-10, O(N sigma_s²): the reference.
    Exact,
}

/// `--device`: where the model runs (docs/gpu.md).
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceArg {
    /// A hardware GPU for frames of a megapixel or more with options it does, else the CPU (silently; -v says).
    Auto,
    /// The CPU.
    Cpu,
    /// The best GPU adapter (software ones included); an error without one.
    Gpu,
}

/// `--hdr`: the transfer function of an HDR display.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum HdrArg {
    /// SMPTE ST 2084 (HDR10): absolute luminance to 10 000 cd/m².
    Pq,
    /// ARIB STD-B67 / BT.2100 HLG, for the 1000 cd/m² reference display.
    Hlg,
}

impl HdrArg {
    /// The library's value.
    pub fn transfer(self) -> eyeadapt_io::Transfer {
        match self {
            Self::Pq => eyeadapt_io::Transfer::Pq,
            Self::Hlg => eyeadapt_io::Transfer::Hlg,
        }
    }
}

/// `--display`: the display stage.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StageArg {
    /// The display's viewer adapted to the picture: the base around the scene's key, towards the display's white.
    Adapted,
    /// As adapted, lowered where the scene's brightest 1.5% would show above the shoulder's knee (daylight scenes).
    Anchored,
    /// The printed chain alone (Eq. 12-13 with one global sigma_disp; betas 5.83 cones, 2.0 rods).
    Paper,
}

impl StageArg {
    /// The model's stage.
    pub fn stage(self) -> Stage {
        match self {
            StageArg::Adapted => Stage::Adapted,
            StageArg::Anchored => Stage::Anchored,
            StageArg::Paper => Stage::Paper,
        }
    }
}

/// `--highlights`.
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum HighlightsArg {
    /// A smooth shoulder above the knee, asymptotic to the display peak.
    Shoulder,
    /// The bare model: clip at the display peak.
    Clip,
}

/// `--format` for `--out-dir`.
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum FormatArg {
    /// 8-bit PNG.
    Png,
    /// 16-bit PNG.
    Png16,
    /// JPEG.
    Jpg,
    /// 16-bit TIFF.
    Tiff,
    /// Half-float OpenEXR, display-linear cd/m².
    Exr,
    /// 10-bit AVIF (with --hdr).
    Avif,
}

impl FormatArg {
    /// The file extension, and whether PNG is 16-bit.
    pub fn extension(self) -> (&'static str, bool) {
        match self {
            Self::Png => ("png", false),
            Self::Png16 => ("png", true),
            Self::Jpg => ("jpg", false),
            Self::Tiff => ("tiff", false),
            Self::Exr => ("exr", false),
            Self::Avif => ("avif", false),
        }
    }
}

/// The model's parameters.
#[derive(Args, Debug, Clone)]
#[command(group(clap::ArgGroup::new("glare_on").args(["glare", "human"]).multiple(true)))]
pub struct ModelArgs {
    /// Spatial sigma of the bilateral filter as a fraction of the larger image side (Eq. 8).
    #[arg(long, value_name = "F", default_value_t = SIGMA_S_RELATIVE, conflicts_with = "sigma_s_px", allow_negative_numbers = true)]
    pub sigma_s: f32,
    /// Spatial sigma of the bilateral filter in pixels (instead of --sigma-s).
    #[arg(long, value_name = "PX", allow_negative_numbers = true)]
    pub sigma_s_px: Option<f32>,
    /// Range sigma of the bilateral filter relative to the centre luminance, sigma_g = F * I_s (Eq. 10); at least
    /// 0.001.
    #[arg(long, value_name = "F", default_value_t = SIGMA_G_RELATIVE, allow_negative_numbers = true)]
    pub sigma_g: f32,
    /// Output for an HDR display with this transfer function, BT.2020 primaries: .png (16-bit, cICP), .avif
    /// (10-bit), .exr (the same display light, linear cd/m²), video (HDR10 for pq). Its defaults: --display-peak
    /// 1000, --display-adaptation 80.
    #[arg(long, value_enum, value_name = "TRANSFER")]
    pub hdr: Option<HdrArg>,
    /// Adaptation level of the display's viewer L_da, cd/m² (Eq. 12-13; the paper: 30-50) [default: 40; 80 with
    /// --hdr: 0.4 of BT.2408's HDR reference white of 203].
    #[arg(long, value_name = "CD_M2", allow_negative_numbers = true)]
    pub display_adaptation: Option<f32>,
    /// Peak luminance of the display, cd/m² (SDR output divides by it) [default: 100; 1000 with --hdr].
    #[arg(long, value_name = "CD_M2", allow_negative_numbers = true)]
    pub display_peak: Option<f32>,
    /// What the output does above the display peak (the shoulder's knee is a fraction of the peak).
    #[arg(long, value_enum, default_value_t = HighlightsArg::Shoulder)]
    pub highlights: HighlightsArg,
    /// Knee of the highlight shoulder, as a fraction of the display peak.
    #[arg(long, value_name = "F", default_value_t = DEFAULT_KNEE, allow_negative_numbers = true)]
    pub knee: f32,
    /// What follows Eq. 12-13: the display's viewer adapted to the picture (dark regions dark, night dark, a
    /// brighter scene brighter), or the printed chain alone (docs/model.md §13).
    #[arg(long, value_enum, default_value_t = StageArg::Adapted)]
    pub display: StageArg,
    /// How the local adaptation (bilateral filter) is computed.
    #[arg(long, value_enum, default_value_t = FilterArg::Fast)]
    pub filter: FilterArg,
    /// Where the model runs: the CPU, or a GPU (Vulkan, Metal, DX12; `eyeadapt info --devices` lists them).
    #[arg(long, value_enum, default_value_t = DeviceArg::Auto)]
    pub device: DeviceArg,
    /// Horizontal field of view of the image, degrees, in (0, 360] (360: an equirectangular panorama): pixels to
    /// visual angle, for --acuity.
    #[arg(long, value_name = "DEG", default_value_t = DEFAULT_FOV_DEGREES, allow_negative_numbers = true)]
    pub fov: f32,
    /// Acuity loss (beyond the paper): detail finer than the eye resolves at each pixel's adaptation luminance
    /// (Shaler 1937 as fitted by Ward Larson et al. 1997) is blurred away; daylight detail is kept.
    #[arg(long)]
    pub acuity: bool,
    /// Veiling glare (beyond the paper): the light the eye scatters, by the CIE General Disability Glare equation
    /// (Vos and van den Berg 1999), is added to the scene before adaptation: bright sources veil their surround.
    #[arg(long)]
    pub glare: bool,
    /// Age of the eye for --glare, years, in [0, 100]: the veil grows with age (1 + (A/62.5)^4).
    #[arg(long, value_name = "YEARS", default_value_t = DEFAULT_AGE, requires = "glare_on", allow_negative_numbers = true)]
    pub glare_age: f32,
    /// Eye pigmentation for --glare, in [0, 1.2]: 0 very dark eyes, 0.5 brown, 1 blue-green, 1.2 very light (CIE
    /// 146:2002); it matters beyond about 30°.
    #[arg(long, value_name = "P", default_value_t = DEFAULT_PIGMENT, requires = "glare_on", allow_negative_numbers = true)]
    pub glare_pigment: f32,
    /// The blue shift (beyond the paper; a depiction convention, not physiology): the rods' light is drawn blue,
    /// CIE (0.25, 0.25), as painters show night (Jensen et al. 2000; Thompson, Shirley and Ferwerda 2002).
    #[arg(long)]
    pub blue_shift: bool,
    /// Human night vision beyond the paper: --acuity and --glare together (not --blue-shift, which is a depiction
    /// convention).
    #[arg(long)]
    pub human: bool,
    /// Over time, the printed light adaptation alone (Eq. 15): without the fast gain that keeps a frame from
    /// showing the eye more than 4 times more sensitive than adapted to its own light (docs/time.md).
    #[arg(long)]
    pub no_fast_gain: bool,
}

impl ModelArgs {
    /// The operator these arguments describe (validated by the library when used).
    pub fn operator(&self) -> StaticOperator {
        let defaults = match self.hdr {
            Some(_) => {
                DisplayViewer { adaptation: DEFAULT_HDR_ADAPTATION, peak: DEFAULT_HDR_PEAK, ..DisplayViewer::default() }
            }
            None => DisplayViewer { adaptation: DEFAULT_ADAPTATION, peak: DEFAULT_PEAK, ..DisplayViewer::default() },
        };
        let display = DisplayViewer {
            adaptation: self.display_adaptation.unwrap_or(defaults.adaptation),
            peak: self.display_peak.unwrap_or(defaults.peak),
            highlights: match self.highlights {
                HighlightsArg::Shoulder => Highlights::Shoulder,
                HighlightsArg::Clip => Highlights::Clip,
            },
            knee: self.knee,
            stage: self.display.stage(),
        };
        StaticOperator {
            sigma_s: match self.sigma_s_px {
                Some(px) => SpatialSigma::Pixels(px),
                None => SpatialSigma::Relative(self.sigma_s),
            },
            sigma_g_relative: self.sigma_g,
            fov: FieldOfView { degrees: self.fov },
            acuity: self.acuity || self.human,
            glare: (self.glare || self.human).then_some(Glare { age: self.glare_age, pigment: self.glare_pigment }),
            blue_shift: self.blue_shift,
            fast_gain: !self.no_fast_gain,
            ..StaticOperator::for_display(display)
        }
    }

    /// The HDR display and its transfer function, with `--hdr`.
    pub fn hdr(&self) -> Option<(HdrDisplay, eyeadapt_io::Transfer)> {
        self.hdr.map(|t| (HdrDisplay::bt2020(self.operator().display), t.transfer()))
    }

    /// The filter strategy.
    pub fn filter(&self) -> &'static dyn AdaptationFilter {
        static GRID: BilateralGrid = BilateralGrid::DEFAULT;
        match self.filter {
            FilterArg::Fast => &GRID,
            FilterArg::Exact => &Exact,
        }
    }
}

/// `eyeadapt map`.
#[derive(Args, Debug)]
pub struct MapArgs {
    /// Input files and their calibration.
    #[command(flatten)]
    pub input: InputArgs,
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Output file (one input only); the type follows the extension: .png .jpg .tif/.tiff .exr (with --hdr: .png
    /// .avif .exr).
    #[arg(short, long, value_name = "OUT", conflicts_with = "out_dir")]
    pub output: Option<PathBuf>,
    /// Output folder for a batch: each input becomes `DIR/NAME.FORMAT`.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Output type with --out-dir.
    #[arg(long, value_enum, default_value_t = FormatArg::Png)]
    pub format: FormatArg,
    /// Bits per channel of PNG output (default 8; TIFF output is 16-bit, JPEG 8-bit).
    #[arg(long, value_parser = ["8", "16"])]
    pub depth: Option<String>,
    /// JPEG quality, 1-100 (default 90; JPEG output only).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=100), allow_negative_numbers = true)]
    pub quality: Option<u8>,
    /// Also write the adaptation maps I_A of cones and rods and the mesopic factor (f32 EXR, cd/m²); one input only.
    #[arg(long, value_name = "FILE")]
    pub save_adaptation: Option<PathBuf>,
}

/// `eyeadapt info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// List the GPU adapters `--device` can use, instead of describing files.
    #[arg(long, exclusive = true)]
    pub devices: bool,
    /// Input files and their calibration.
    #[command(flatten)]
    pub input: InputArgs,
    /// Print JSON (one array of objects) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Horizontal field of view of the image, degrees, as `map --fov`: the pixels per degree reported.
    #[arg(long, value_name = "DEG", default_value_t = DEFAULT_FOV_DEGREES, allow_negative_numbers = true)]
    pub fov: f32,
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_argument_definitions_are_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }

    #[test]
    fn every_subcommand_parses_its_documented_example() {
        use clap::Parser;
        for line in [
            "eyeadapt map a.exr -o a.png",
            "eyeadapt map a.exr -o a.png --hdr pq --display-peak 600",
            "eyeadapt sequence frames/ -o out.mp4 --fps 30 --start-adapted-to 1000 --time-course fitted",
            "eyeadapt sequence frames/ -o out.mkv --encoder ffmpeg --depth 10 --preset slow",
            "eyeadapt simulate --before 1000 --scene a.exr -o dir --video v.mp4 --encoder embedded",
            "eyeadapt simulate --before 1000 --scene a.exr --at 1s,1m -o dir",
            "eyeadapt validate tvi -o dir",
            "eyeadapt view a.exr b.hdr --port 8080 --no-open",
            "eyeadapt map a.exr -o a.png --device gpu",
            "eyeadapt info --devices",
        ] {
            super::Cli::try_parse_from(line.split_whitespace()).unwrap_or_else(|e| panic!("{line}: {e}"));
        }
    }
}
