//! `eyeadapt simulate`: how a scene looks at given times after the light changes (the paper's Fig. 9 and 12),
//! as frames, a contact sheet with the times under the frames, and a time-lapse video.

use crate::args::{Before, InputArgs, SimulateArgs};
use crate::device_choice::AnyAdapter;
use crate::frames::{progress, FrameSink};
use crate::map::ImageKind;
use crate::usage::Usage;
use crate::video::Request;
use crate::{duration, plot, scene};
use anyhow::{bail, Context, Result};
use eyeadapt_model::adapter::PreAdaptation;
use eyeadapt_model::temporal::TimeCourse;
use eyeadapt_model::{Adapter, Frame, StaticOperator};
use std::path::{Path, PathBuf};

fn scene_input(args: &SimulateArgs) -> InputArgs {
    InputArgs { select: args.select.clone(), ..InputArgs::single(&args.scene, args.scale, args.scene_luminance) }
}

/// What the eye saw before the light changed: `before`, with its file loaded as `before_frame`.
fn pre_adaptation<'a>(before: &Before, before_frame: Option<&'a Frame>) -> Result<PreAdaptation<'a>> {
    Ok(match (before, before_frame) {
        (Before::Luminance(l), _) => PreAdaptation::Luminance(*l),
        (Before::File(_), Some(frame)) => PreAdaptation::Scene(frame),
        (Before::File(p), None) => bail!("{}: not loaded", p.display()),
    })
}

/// A fresh adapter on the CPU, pre-adapted to `before` (`before_frame`: that file, loaded) for `duration` seconds,
/// with the light changing at t = 0: `simulate`'s eye, and the viewer's.
pub fn adapter<'f>(
    op: StaticOperator,
    filter: &'f dyn eyeadapt_model::filter::AdaptationFilter,
    course: TimeCourse,
    before: &Before,
    before_frame: Option<&Frame>,
    duration: f64,
) -> Result<Adapter<'f>> {
    let mut a = Adapter::new(op, filter, course)?;
    a.pre_adapt(pre_adaptation(before, before_frame)?, duration, 0.0)?;
    Ok(a)
}

/// [`adapter`] as `args` say, on the device chosen.
fn args_adapter<'f>(
    args: &SimulateArgs,
    op: StaticOperator,
    (gpu, filter): (Option<eyeadapt_gpu::Gpu>, &'f dyn eyeadapt_model::filter::AdaptationFilter),
    before: &Option<Frame>,
) -> Result<AnyAdapter<'f>> {
    let mut a = AnyAdapter::new(gpu, op, filter, args.time_course.course())?;
    a.pre_adapt(pre_adaptation(&args.before, before.as_ref())?, args.before_duration, 0.0)?;
    Ok(a)
}

/// Run `simulate`; returns the frames written.
pub fn run(args: &SimulateArgs, overwrite: bool, verbose: u8) -> Result<Vec<PathBuf>> {
    let op = args.model.operator();
    op.validate().map_err(|e| crate::usage::Usage(e.to_string()))?;
    let mut devices = crate::device_choice::Devices::new(args.model.device, &op, args.model.filter, None, verbose)?;
    scene_input(args).checked_calibration()?;
    let mut times = args.at.0.clone();
    times.sort_by(f64::total_cmp);
    times.dedup();
    if times.is_empty() {
        return Err(Usage("--at needs at least one time".into()).into());
    }
    let sheet_format = args.contact_sheet.as_deref().map(SheetFormat::of).transpose()?;
    let hdr = args.model.hdr();
    if let (Some(sheet), Some(_)) = (&args.contact_sheet, hdr) {
        return Err(Usage(format!(
            "{}: a contact sheet is an SDR picture; with --hdr the frames are HDR PNGs (leave out --contact-sheet)",
            sheet.display()
        ))
        .into());
    }
    let request = Request { encoder: args.encoder, ten_bit: false, preset: None, hdr };
    let video = args.video.as_deref().map(|v| crate::video::plan(v, args.fps, request)).transpose()?;
    if let Some(v) = video.as_ref().filter(|_| verbose > 0) {
        eprintln!("video: {} -> {}", v.describe(), v.path().display());
    }
    let frame_paths: Vec<PathBuf> = times.iter().map(|&t| args.output.join(duration::frame_name(t))).collect();
    let extra = [args.contact_sheet.as_deref(), args.video.as_deref()];
    crate::usage::refuse_existing(
        frame_paths.iter().map(|p| p.as_path()).chain(extra.into_iter().flatten()),
        overwrite,
    )?;
    crate::usage::refuse_missing_folders(extra.into_iter().flatten(), &[args.output.as_path()])?;
    let scene = scene::load(&args.scene, &scene_input(args))?;
    let before = match &args.before {
        Before::File(p) => {
            let size = (scene.frame.width(), scene.frame.height());
            Some(scene::load_before(p, &scene_input(args), size)?.frame)
        }
        Before::Luminance(_) => None,
    };
    let filter = args.model.filter();
    let gpu = devices.gpu_for(scene.frame.width() * scene.frame.height())?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create the folder", args.output.display()))?;
    let mut a = args_adapter(args, op, (gpu.clone(), filter), &before)?;
    let mut written = Vec::new();
    let bar = progress(times.len(), "frames");
    for (&t, path) in times.iter().zip(frame_paths) {
        if crate::interrupt::requested() {
            bar.finish_and_clear();
            let msg = format!(
                "{} of {} written to {}",
                written.len(),
                crate::frames::count(times.len()),
                args.output.display()
            );
            return Err(crate::interrupt::Interrupted(msg).into());
        }
        let frame = a.process(&scene.frame, t)?;
        ImageKind::png(hdr).write(&path, frame, &op.display)?;
        written.push(path);
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let (Some(sheet), Some(format)) = (&args.contact_sheet, sheet_format) {
        contact_sheet(sheet, format, &written, &times, (scene.frame.width(), scene.frame.height()))?;
    }
    if let Some(plan) = video {
        let path = plan.path().to_owned();
        let mut a = args_adapter(args, op, (gpu, filter), &before)?;
        let mut sink = FrameSink::video(plan);
        let step = args.speedup / args.fps;
        let frames = (args.duration / step).floor() as usize + 1;
        let bar = progress(frames, "video frames");
        let mut encoded = 0;
        for i in 0..frames {
            if crate::interrupt::requested() {
                break; // the time-lapse so far is finished and kept
            }
            let t = i as f64 * step;
            sink.write(i, a.process(&scene.frame, t)?, &op.display)?;
            encoded += 1;
            bar.inc(1);
        }
        bar.finish_and_clear();
        sink.finish()?;
        if crate::interrupt::requested() {
            let msg = match encoded {
                0 => format!("{} written to {}, no video", crate::frames::count(written.len()), args.output.display()),
                n => format!("{n} of {} written to {}", crate::frames::count(frames), path.display()),
            };
            return Err(crate::interrupt::Interrupted(msg).into());
        }
    }
    Ok(written)
}

/// The file type of a contact sheet, by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SheetFormat {
    Png,
    Jpeg,
}

impl SheetFormat {
    fn of(path: &Path) -> std::result::Result<Self, Usage> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Self::Png),
            Some("jpg" | "jpeg") => Ok(Self::Jpeg),
            _ => Err(Usage(format!("{}: a contact sheet is .png or .jpg", path.display()))),
        }
    }
}

/// JPEG quality of a contact sheet.
const SHEET_QUALITY: u8 = 90;

/// A grid of the frames with the time after the change under each: an SVG of the PNG frames, rasterised.
fn contact_sheet(
    path: &Path,
    format: SheetFormat,
    frames: &[PathBuf],
    times: &[f64],
    (w, h): (usize, usize),
) -> Result<()> {
    let columns = frames.len().min(4);
    let rows = frames.len().div_ceil(columns);
    let cell_w = 320.0;
    let cell_h = cell_w * h as f64 / w as f64;
    let (pad, label) = (12.0, 34.0);
    let width = columns as f64 * (cell_w + pad) + pad;
    let height = rows as f64 * (cell_h + label + pad) + pad;
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="{width}" height="{height}"><rect width="100%" height="100%" fill="white"/>"#
    );
    for (i, (frame, &t)) in frames.iter().zip(times).enumerate() {
        let (c, r) = (i % columns, i / columns);
        let x = pad + c as f64 * (cell_w + pad);
        let y = pad + r as f64 * (cell_h + label + pad);
        let href = frame.canonicalize().unwrap_or_else(|_| frame.clone());
        svg.push_str(&format!(
            r#"<image x="{x}" y="{y}" width="{cell_w}" height="{cell_h}" xlink:href="{}"/><text x="{}" y="{}" font-family="sans-serif" font-size="20" text-anchor="middle">{}</text>"#,
            href.display(),
            x + cell_w / 2.0,
            y + cell_h + 24.0,
            pretty(t)
        ));
    }
    svg.push_str("</svg>");
    match format {
        SheetFormat::Png => plot::write(path, &plot::png(&svg)?),
        SheetFormat::Jpeg => {
            let pixmap = plot::raster(&svg)?;
            // Opaque (a white background), so the premultiplied RGBA is plain RGB and alpha.
            let rgb: Vec<u8> = pixmap.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
            let rgb = image::RgbImage::from_raw(pixmap.width(), pixmap.height(), rgb).context("the sheet's size")?;
            let mut jpeg = Vec::new();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, SHEET_QUALITY)
                .encode_image(&rgb)
                .context("encoding the contact sheet")?;
            plot::write(path, &jpeg)
        }
    }
}

/// "1 s", "16 min", "1 min 30 s".
fn pretty(t: f64) -> String {
    duration::label(t)
        .replace('h', " h ")
        .replace('m', " min ")
        .replace('s', " s")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}
