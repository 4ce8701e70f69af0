//! `eyeadapt map`: files in, display images out. Glue only: every pixel loop lives in the libraries.

use crate::args::MapArgs;
use crate::device_choice::{Devices, Mapper};
use crate::scene;
use crate::usage::{failures, is_usage, refuse_existing, Usage};
use anyhow::{bail, Context, Result};
use eyeadapt_io::hdr_png::ContentLight;
use eyeadapt_io::{HdrFormat, OutputFormat, SdrFormat, Transfer};
use eyeadapt_model::display::{DisplayViewer, HdrDisplay};
use eyeadapt_model::mesopic::mesopic_factor;
use eyeadapt_model::{Frame, Plane, StaticOperator};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One input and where it goes.
struct Job {
    input: PathBuf,
    output: PathBuf,
    kind: ImageKind,
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Refuse options that the output type would ignore: `--depth` is for PNG, `--quality` for JPEG.
pub fn check_format_options(
    output: &Path,
    format: OutputFormat,
    depth: Option<&str>,
    quality: Option<u8>,
) -> std::result::Result<(), Usage> {
    use eyeadapt_io::SdrFormat;
    let png = matches!(format, OutputFormat::Sdr(SdrFormat::Png8 | SdrFormat::Png16));
    let jpeg = matches!(format, OutputFormat::Sdr(SdrFormat::Jpeg(_)));
    if depth.is_some() && !png {
        return Err(Usage(format!(
            "{}: --depth is for PNG output (TIFF is written 16-bit, JPEG 8-bit, EXR half float)",
            output.display()
        )));
    }
    if quality.is_some() && !jpeg {
        return Err(Usage(format!("{}: --quality is for JPEG output", output.display())));
    }
    Ok(())
}

/// The HDR file type for an output of `format` with `--hdr`: PNG (16-bit), AVIF or EXR; other types are usage
/// errors.
fn hdr_format(
    output: &Path,
    format: OutputFormat,
    depth: Option<&str>,
) -> std::result::Result<eyeadapt_io::HdrFormat, Usage> {
    use eyeadapt_io::{HdrFormat, SdrFormat};
    match format {
        OutputFormat::Sdr(SdrFormat::Png8 | SdrFormat::Png16) if depth == Some("8") => {
            Err(Usage(format!("{}: a PNG for an HDR display is 16-bit (--depth 8 is for SDR PNG)", output.display())))
        }
        OutputFormat::Sdr(SdrFormat::Png8 | SdrFormat::Png16) => Ok(HdrFormat::Png),
        OutputFormat::Exr => Ok(HdrFormat::Exr),
        OutputFormat::Avif => Ok(HdrFormat::Avif),
        _ => Err(Usage(format!(
            "{}: --hdr writes .png (16-bit PQ or HLG), .avif or .exr (linear cd/m²), not JPEG or TIFF",
            output.display()
        ))),
    }
}

/// What an output image is written as, decided once, when the command is checked (by `map` and by a sequence of
/// image frames).
#[derive(Clone, Copy)]
pub enum ImageKind {
    /// SDR images of the display.
    Sdr(SdrFormat),
    /// Half-float EXR of the display luminance, cd/m².
    Exr,
    /// For an HDR display (`--hdr`): its display and transfer function, and the file type.
    Hdr(HdrDisplay, Transfer, HdrFormat),
}

/// What writing an image found.
pub enum Written {
    /// SDR: the pixels with a channel at the top code.
    Sdr { at_top: usize },
    /// EXR.
    Exr,
    /// HDR: the transfer function and the picture's content light levels.
    Hdr { transfer: Transfer, levels: ContentLight },
}

impl ImageKind {
    /// The kind of an output of type `format` with `--hdr` as `hdr` says and `--depth`: AVIF needs `--hdr`, and
    /// `--hdr` writes PNG (16-bit), AVIF or EXR.
    pub fn of(
        output: &Path,
        format: OutputFormat,
        hdr: Option<(HdrDisplay, Transfer)>,
        depth: Option<&str>,
    ) -> std::result::Result<Self, Usage> {
        Ok(match (hdr, format) {
            (Some((hdr, transfer)), format) => ImageKind::Hdr(hdr, transfer, hdr_format(output, format, depth)?),
            (None, OutputFormat::Sdr(f)) => ImageKind::Sdr(f),
            (None, OutputFormat::Exr) => ImageKind::Exr,
            (None, OutputFormat::Avif) => {
                return Err(Usage(format!(
                    "{}: AVIF output is for HDR displays: give --hdr pq or --hdr hlg (SDR: .png, .jpg)",
                    output.display()
                )))
            }
            (None, _) => return Err(Usage(format!("{}: not an output format of this version", output.display()))),
        })
    }

    /// What `simulate` writes, and the viewer serves: a PNG, 8-bit for SDR, 16-bit with the transfer function with
    /// `--hdr` (as `map -o x.png` without `--depth`).
    pub fn png(hdr: Option<(HdrDisplay, Transfer)>) -> Self {
        match hdr {
            Some((hdr, transfer)) => ImageKind::Hdr(hdr, transfer, HdrFormat::Png),
            None => ImageKind::Sdr(SdrFormat::Png8),
        }
    }

    /// Write `frame` (display luminance, cd/m², shown on `display`) to `path`, atomically: the bytes of
    /// [`ImageKind::encode`].
    pub fn write(self, path: &Path, frame: Frame, display: &DisplayViewer) -> eyeadapt_io::Result<Written> {
        eyeadapt_io::atomic::write_atomically(path, |out| self.encode(out, frame, display))
    }

    /// Encode `frame` (display luminance, cd/m², shown on `display`) to `out`: the one encoding of every image the
    /// commands write, to a file or to memory.
    pub fn encode<W: std::io::Write + std::io::Seek + Send>(
        self,
        out: W,
        frame: Frame,
        display: &DisplayViewer,
    ) -> std::result::Result<Written, eyeadapt_io::FileErrorKind> {
        Ok(match self {
            ImageKind::Sdr(f) => Written::Sdr { at_top: eyeadapt_io::encode_display_sdr(out, &frame, display, f)? },
            ImageKind::Exr => {
                eyeadapt_io::encode_exr(out, &frame, Some(1.0))?;
                Written::Exr
            }
            ImageKind::Hdr(hdr, transfer, f) => {
                Written::Hdr { transfer, levels: eyeadapt_io::encode_display_hdr(out, frame, &hdr, transfer, f)? }
            }
        })
    }
}

/// Work out every output path and check them all before anything is written.
fn plan(args: &MapArgs) -> std::result::Result<Vec<Job>, Usage> {
    let inputs = &args.input.inputs;
    if let Some(dir) = inputs.iter().find(|i| i.is_dir()) {
        return Err(Usage(format!(
            "{}: a folder; map takes files (e.g. '{}/*.exr' with --out-dir OUT); for the frames of a sequence, \
             use 'eyeadapt sequence {} -o OUT'",
            dir.display(),
            dir.display(),
            dir.display()
        )));
    }
    let depth16 = args.depth.as_deref() == Some("16");
    let quality = args.quality.unwrap_or(DEFAULT_QUALITY);
    let outputs: Vec<PathBuf> = match (&args.output, &args.out_dir) {
        (Some(o), _) if inputs.len() == 1 => vec![o.clone()],
        (Some(_), _) => return Err(Usage("-o takes one input; use --out-dir for several".into())),
        (None, Some(dir)) => {
            let (ext, _) = args.format.extension();
            let stem = |i: &PathBuf| i.file_stem().unwrap_or(i.as_os_str()).to_owned();
            inputs
                .iter()
                .map(|i| {
                    // Inputs that share a stem (scene.exr, scene.hdr) keep their extension: scene.exr.png.
                    let shared = inputs.iter().filter(|j| stem(j) == stem(i)).count() > 1;
                    let name = if shared { i.file_name().unwrap_or(i.as_os_str()).to_owned() } else { stem(i) };
                    let mut name = name;
                    name.push(".");
                    name.push(ext);
                    dir.join(name)
                })
                .collect()
        }
        (None, None) => return Err(Usage("give -o OUT (one input) or --out-dir DIR (any number of inputs)".into())),
    };
    if args.save_adaptation.is_some() && inputs.len() > 1 {
        return Err(Usage("--save-adaptation takes one input".into()));
    }
    let mut jobs = Vec::new();
    for (input, output) in inputs.iter().zip(outputs) {
        let (_, png16) = args.format.extension();
        let format = OutputFormat::from_path(&output, depth16 || (args.out_dir.is_some() && png16), quality)
            .ok_or_else(|| {
                Usage(format!("{}: unknown output type (use .png .jpg .tif .exr .avif)", output.display()))
            })?;
        check_format_options(&output, format, args.depth.as_deref(), args.quality)?;
        let kind = ImageKind::of(&output, format, args.model.hdr(), args.depth.as_deref())?;
        if let Some(clash) = inputs.iter().find(|i| same_file(i, &output)) {
            return Err(Usage(format!("{}: output would overwrite the input {}", output.display(), clash.display())));
        }
        if jobs.iter().any(|j: &Job| j.output == output) {
            return Err(Usage(format!("{}: two inputs would write this same output", output.display())));
        }
        jobs.push(Job { input: input.clone(), output, kind });
    }
    if let Some(a) = &args.save_adaptation {
        if inputs.iter().any(|i| same_file(i, a)) || jobs.iter().any(|j| j.output == *a) {
            return Err(Usage(format!("{}: adaptation map would overwrite another file", a.display())));
        }
    }
    Ok(jobs)
}

fn map_one(
    job: &Job,
    args: &MapArgs,
    op: &StaticOperator,
    executor: &mut Mapper,
    verbose: u8,
    bar: &ProgressBar,
) -> Result<()> {
    let t0 = Instant::now();
    let stage = |what: &str| bar.set_message(format!("{}: {what}", job.input.display()));
    stage("reading");
    if let Ok((w, h)) = eyeadapt_io::probe_size(&job.input, &args.input.read_options()) {
        executor.prepare(w * h);
    }
    let s = scene::load(&job.input, &args.input)?;
    let t_read = t0.elapsed();
    stage("mapping");
    let scene::Scene { info, calibration, frame } = s;
    // On the CPU the scene's buffer becomes the display frame (peak memory: no second frame).
    let (display, adaptation, filter) =
        executor.map(op, args.model.filter(), frame).with_context(|| format!("{}", job.input.display()))?;
    let t_map = t0.elapsed() - t_read;
    let (w, h) = (display.width(), display.height());
    stage("writing");
    let written = job.kind.write(&job.output, display, &op.display)?;
    // --save-adaptation keeps the command on the CPU (Devices::new), which returns the maps.
    if let (Some(path), Some(adaptation)) = (&args.save_adaptation, adaptation) {
        let mes: Vec<f32> = adaptation.cone.values().iter().map(|&v| mesopic_factor(v)).collect();
        let mes = Plane::new(w, h, mes).expect("same size");
        let [cone, rod, mesopic] = eyeadapt_io::exr::ADAPTATION_CHANNELS;
        let planes = [(cone, &adaptation.cone), (rod, &adaptation.rod), (mesopic, &mes)];
        eyeadapt_io::write_planes(path, &planes)?;
    }
    if verbose > 0 {
        let total = t0.elapsed();
        let mut report = format!(
            "{} -> {}: {w}x{h} {}, calibration {} = {} cd/m² per unit, primaries {}, filter {}, sigma_s {:.1} px, \
             fov {}° ({:.1} px/°), acuity {}, glare {}, blue shift {}, display stage {}\n  read {:.0} ms, map {:.0} ms, write {:.0} ms",
            job.input.display(),
            job.output.display(),
            info.format,
            calibration.source,
            calibration.scale,
            info.primaries_source,
            filter,
            op.kernel(w, h).sigma_s,
            op.fov.degrees,
            op.fov.pixels_per_degree(w),
            if op.acuity { "on" } else { "off" },
            glare_text(op.glare.as_ref()),
            if op.blue_shift { "on" } else { "off" },
            stage_text(op.display.stage),
            ms(t_read),
            ms(t_map),
            ms(total - t_read - t_map)
        );
        if let Some(hint) = crate::info::panorama_hint(w, h, op.fov.degrees) {
            report.push_str(&format!("\n  hint: {hint}"));
        }
        if let Written::Sdr { at_top } = written {
            let clipped = at_top as f32 / (w * h).max(1) as f32;
            report.push_str(&format!(", {:.2}% of pixels at the display peak", 100.0 * clipped));
        }
        if let Written::Hdr { transfer, levels } = written {
            report.push_str(&format!(
                "\n  HDR display: {}, BT.2020, peak {} cd/m², viewer adapted to {} cd/m²; MaxCLL {:.0} cd/m², \
                 MaxFALL {:.1} cd/m²",
                transfer.name(),
                op.display.peak,
                op.display.adaptation,
                levels.max_cll,
                levels.max_fall
            ));
        }
        if let (Some((layer, reason)), true) = (&info.layer, info.layers.len() > 1) {
            let label = eyeadapt_io::exr::layer_label(layer);
            report.push_str(&format!(
                "\n  layer {label} ({}; layers: {})",
                reason.describe(),
                eyeadapt_io::exr::layer_list(&info.layers)
            ));
        }
        let z = info.sanitized;
        if !z.is_clean() {
            report.push_str(&format!("\n  {}", crate::info::sanitized_text(&z)));
        }
        bar.suspend(|| eprintln!("{report}"));
    }
    Ok(())
}

/// `--glare` in words for `-v`: "off", or the eye and the share of each pixel's light it scatters.
pub fn glare_text(glare: Option<&eyeadapt_model::glare::Glare>) -> String {
    match glare {
        None => "off".to_string(),
        Some(g) => format!(
            "on ({} years, pigment {}: {:.1}% of each pixel's light scattered)",
            g.age,
            g.pigment,
            100.0 * g.scattered_fraction()
        ),
    }
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// JPEG quality when `--quality` is not given.
pub const DEFAULT_QUALITY: u8 = 90;

/// Run `map`; returns the number of files that failed, or a usage error (or, for one input, its error).
pub fn run(args: &MapArgs, verbose: u8, overwrite: bool) -> Result<usize> {
    let jobs = plan(args)?;
    args.input.checked_calibration()?;
    let outputs = || jobs.iter().map(|j| j.output.as_path()).chain(args.save_adaptation.as_deref());
    refuse_existing(outputs(), overwrite)?;
    crate::usage::refuse_missing_folders(outputs(), &args.out_dir.iter().map(|d| d.as_path()).collect::<Vec<_>>())?;
    let op = args.model.operator();
    if let Err(e) = op.validate() {
        bail!(Usage(e.to_string()));
    }
    let save = "--save-adaptation writes the adaptation maps, which the GPU path does not read back (use --device cpu)";
    let devices =
        Devices::new(args.model.device, &op, args.model.filter, args.save_adaptation.as_ref().map(|_| save), verbose)?;
    let mut executor = Mapper::new(devices);
    let bar = if jobs.len() > 1 && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(jobs.len() as u64);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} {wide_msg} [{elapsed_precise}<{eta_precise}]")
                .expect("valid template"),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let mut failed: Vec<&Path> = Vec::new();
    for (done, job) in jobs.iter().enumerate() {
        if crate::interrupt::requested() {
            bar.finish_and_clear();
            let msg = format!("{} of {} files written{}", done - failed.len(), jobs.len(), failures(&failed));
            return Err(crate::interrupt::Interrupted(msg).into());
        }
        if let Err(e) = map_one(job, args, &op, &mut executor, verbose, &bar) {
            if is_usage(&e) || jobs.len() == 1 {
                bar.finish_and_clear();
                return Err(e);
            }
            failed.push(&job.input);
            bar.suspend(|| eprintln!("error: {e:#}"));
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if jobs.len() > 1 && !failed.is_empty() {
        eprintln!("{} of {} files written{}", jobs.len() - failed.len(), jobs.len(), failures(&failed));
    }
    Ok(failed.len())
}

/// `map -v`'s words for the display stage: which, and why it is the default (docs/model.md §13).
fn stage_text(stage: eyeadapt_model::display::Stage) -> &'static str {
    match stage {
        eyeadapt_model::display::Stage::Paper => "paper (Eq. 12-13 alone, betas 5.83 cones / 2.0 rods)",
        eyeadapt_model::display::Stage::Anchored => {
            "anchored (the display's viewer adapted to the picture, its brightest 1.5% at most at the shoulder's knee: \
              daylight scenes out of the shoulder; the default is adapted)"
        }
        _ => {
            "adapted (the default: the display's viewer adapted to the picture, so dark regions read dark and \
              night is dark; --display paper for the printed chain)"
        }
    }
}
