//! `eyeadapt simulate`: how a scene looks at given times after the light changes (the paper's Fig. 9 and 12),
//! as frames, a contact sheet with the times under the frames, and a time-lapse video.

use crate::args::{Before, InputArgs, SimulateArgs};
use crate::frames::FrameSink;
use crate::{plot, scene, timing};
use anyhow::{bail, Context, Result};
use eyeadapt_model::adapter::PreAdaptation;
use eyeadapt_model::{Adapter, StaticOperator};
use std::path::{Path, PathBuf};

fn scene_input(args: &SimulateArgs) -> InputArgs {
    InputArgs::single(&args.scene, args.scale, args.scene_luminance)
}

/// A fresh adapter, pre-adapted as the arguments say.
fn adapter<'f>(
    args: &SimulateArgs,
    op: StaticOperator,
    filter: &'f dyn eyeadapt_model::filter::AdaptationFilter,
    before: &Option<eyeadapt_model::Frame>,
) -> Result<Adapter<'f>> {
    let mut a = Adapter::new(op, filter, args.time_course.course())?;
    match (&args.before, before) {
        (Before::Luminance(l), _) => a.pre_adapt(PreAdaptation::Luminance(*l), args.before_duration, 0.0)?,
        (Before::File(_), Some(frame)) => a.pre_adapt(PreAdaptation::Scene(frame), args.before_duration, 0.0)?,
        (Before::File(p), None) => bail!("{}: not loaded", p.display()),
    }
    Ok(a)
}

/// Run `simulate`; returns the frames written.
pub fn run(args: &SimulateArgs, overwrite: bool) -> Result<Vec<PathBuf>> {
    let op = args.model.operator();
    op.validate().map_err(|e| crate::map::Usage(e.to_string()))?;
    scene_input(args).checked_calibration()?;
    let mut times = args.at.0.clone();
    times.sort_by(f64::total_cmp);
    times.dedup();
    if times.is_empty() {
        return Err(crate::map::Usage("--at needs at least one time".into()).into());
    }
    let frame_paths: Vec<PathBuf> =
        times.iter().enumerate().map(|(i, &t)| args.output.join(format!("{i:02}_{}.png", timing::label(t)))).collect();
    let extra = [args.contact_sheet.as_deref(), args.video.as_deref()];
    crate::map::refuse_existing(frame_paths.iter().map(|p| p.as_path()).chain(extra.into_iter().flatten()), overwrite)?;
    let scene = scene::load(&args.scene, &scene_input(args))?;
    let before = match &args.before {
        Before::File(p) => {
            let size = (scene.frame.width(), scene.frame.height());
            Some(scene::load_before(p, &InputArgs::single(p, None, None), size)?.frame)
        }
        Before::Luminance(_) => None,
    };
    let filter = args.model.filter();
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create the folder", args.output.display()))?;
    let mut a = adapter(args, op, filter.as_ref(), &before)?;
    let mut written = Vec::new();
    for (&t, path) in times.iter().zip(frame_paths) {
        if crate::interrupt::requested() {
            return Err(crate::interrupt::Interrupted(format!("{} frames written", written.len())).into());
        }
        let frame = a.process(&scene.frame, t)?.display;
        eyeadapt_io::write_display_sdr(&path, &frame, &op.display, eyeadapt_io::SdrFormat::Png8)?;
        written.push(path);
    }
    if let Some(sheet) = &args.contact_sheet {
        contact_sheet(sheet, &written, &times, (scene.frame.width(), scene.frame.height()))?;
    }
    if let Some(video) = &args.video {
        let mut a = adapter(args, op, filter.as_ref(), &before)?;
        let mut sink = FrameSink::new(video, args.fps, "8", 90, "veryfast")?;
        let step = args.speedup / args.fps;
        let frames = (args.duration / step).floor() as usize + 1;
        for i in 0..frames {
            if crate::interrupt::requested() {
                break; // keep the time-lapse so far
            }
            let t = i as f64 * step;
            sink.write(i, a.process(&scene.frame, t)?.display, &op.display)?;
        }
        sink.finish()?;
    }
    Ok(written)
}

/// A grid of the frames with the time after the change under each: an SVG of the PNG frames, rasterised.
fn contact_sheet(path: &Path, frames: &[PathBuf], times: &[f64], (w, h): (usize, usize)) -> Result<()> {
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
    plot::write(path, &plot::png(&svg)?)
}

/// "1 s", "16 min", "1 min 30 s".
fn pretty(t: f64) -> String {
    timing::label(t)
        .replace('h', " h ")
        .replace('m', " min ")
        .replace('s', " s")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}
