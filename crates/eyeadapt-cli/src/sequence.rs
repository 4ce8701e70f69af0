//! `eyeadapt sequence`: frames in, adapted frames out, streamed. A reader thread decodes the next frames while the
//! adapter works and a writer thread encodes the last ones, with at most two frames queued on each side, so memory
//! stays that of a few frames whatever the length of the sequence.

use crate::args::{Before, SequenceArgs};
use crate::frames::{expand, progress, FrameSink};
use crate::scene;
use anyhow::{Context, Result};
use eyeadapt_model::adapter::PreAdaptation;
use eyeadapt_model::calibration;
use eyeadapt_model::Frame;
use std::sync::mpsc::sync_channel;

/// Every frame's header, before the first frame is written: each must read, and give the first frame's size. A job
/// that would stop at frame 500 for a frame of another size stops here instead, with nothing written (damaged pixels
/// past a good header still end the job where they are, keeping the frames before them).
fn check_headers(files: &[std::path::PathBuf], options: &eyeadapt_io::ReadOptions) -> Result<()> {
    let size = eyeadapt_io::probe_size(&files[0], options)?;
    for path in &files[1..] {
        let (w, h) = eyeadapt_io::probe_size(path, options)?;
        if (w, h) != size {
            anyhow::bail!(
                "{}: {w}x{h}, but the first frame ({}) is {}x{}: every frame of a sequence must have the first's \
                 size (nothing was written)",
                path.display(),
                files[0].display(),
                size.0,
                size.1
            );
        }
    }
    Ok(())
}

/// Run `sequence`; returns the number of frames written.
pub fn run(args: &SequenceArgs, overwrite: bool, verbose: u8) -> Result<usize> {
    args.input.checked_calibration()?;
    let files = expand(&args.input.inputs)?;
    let op = args.model.operator();
    op.validate().map_err(|e| crate::usage::Usage(e.to_string()))?;
    let mut devices = crate::device_choice::Devices::new(args.model.device, &op, args.model.filter, None, verbose)?;
    let mut sink = FrameSink::new(
        &args.output,
        args.fps,
        args.depth.as_deref(),
        args.quality,
        args.encoder,
        args.preset.as_deref(),
        args.model.hdr(),
    )
    .map_err(|e| crate::usage::Usage(format!("{e:#}")))?;
    if let Some(encoder) = sink.video_encoder().filter(|_| verbose > 0) {
        eprintln!("video: {encoder} -> {}", args.output.display());
    }
    for (i, f) in files.iter().enumerate() {
        if sink.image_path(i + 1).is_some_and(|o| o.canonicalize().ok() == f.canonicalize().ok()) {
            return Err(crate::usage::Usage(format!("{}: output would overwrite an input", f.display())).into());
        }
    }
    let outputs: Vec<std::path::PathBuf> = match sink.image_path(1) {
        Some(_) => (1..=files.len()).filter_map(|i| sink.image_path(i)).collect(),
        None => vec![args.output.clone()],
    };
    crate::usage::refuse_existing(outputs.iter().map(|p| p.as_path()), overwrite)?;
    // A frame pattern's folder is one to fill; a video's is the folder of an output file.
    let pattern_folder = sink.image_path(1).and_then(|p| p.parent().map(std::path::Path::to_path_buf));
    crate::usage::refuse_missing_folders(
        outputs.iter().map(|p| p.as_path()),
        &pattern_folder.as_deref().into_iter().collect::<Vec<_>>(),
    )?;
    check_headers(&files, &args.input.read_options())?;
    // Calibration: resolved on the first frame, then kept, so a change of light stays a change of light. The first
    // frame, read for it, is the first one mapped (not read twice).
    let first = scene::load(&files[0], &args.input)?;
    let scale = first.calibration.scale;
    let filter = args.model.filter();
    let gpu = devices.gpu_for(first.frame.width() * first.frame.height())?;
    let mut adapter = crate::device_choice::AnyAdapter::new(gpu, op, filter, args.time_course.course())?;
    match &args.start_adapted_to {
        Some(Before::Luminance(l)) => adapter.pre_adapt(PreAdaptation::Luminance(*l), args.pre_adaptation_time, 0.0)?,
        Some(Before::File(path)) => {
            let size = (first.frame.width(), first.frame.height());
            let before = scene::load_before(path, &args.input, size)?;
            adapter.pre_adapt(PreAdaptation::Scene(&before.frame), args.pre_adaptation_time, 0.0)?;
        }
        None => {}
    }
    let bar = progress(files.len(), "frames");
    let input = args.input.clone();
    let display = op.display;
    // A frame that cannot be read or mapped ends the job there: the frames before it are finished and kept (a
    // shorter video, as after Ctrl-C), and the error says how many were written.
    let mut failure: Option<anyhow::Error> = None;
    let written = std::thread::scope(|s| -> Result<usize> {
        let (frames_tx, frames_rx) = sync_channel::<Result<Frame>>(2);
        // `None` closes the output; a writer whose channel closes without it abandons a video (an error upstream).
        let (out_tx, out_rx) = sync_channel::<Option<(usize, Frame)>>(2);
        let files = &files;
        s.spawn(move || {
            if frames_tx.send(Ok(first.frame)).is_err() {
                return;
            }
            for path in &files[1..] {
                let frame = eyeadapt_io::read(path, &input.read_options()).map_err(anyhow::Error::from).map(|img| {
                    let mut f = img.frame;
                    calibration::to_luminance(&mut f, scale);
                    f
                });
                if frames_tx.send(frame).is_err() {
                    return;
                }
            }
        });
        let writer = s.spawn(move || -> Result<usize> {
            let mut n = 0;
            for message in out_rx {
                let Some((index, frame)) = message else {
                    sink.finish()?;
                    return Ok(n);
                };
                sink.write(index, frame, &display)?;
                n += 1;
            }
            anyhow::bail!("stopped after {n} frames")
        });
        // Frames started and not yet done, in order (on the GPU one is in flight while the next is read).
        let mut started = std::collections::VecDeque::new();
        let mut stopped = false;
        for (i, frame) in frames_rx.into_iter().enumerate() {
            if crate::interrupt::requested() {
                break; // the frames so far are finished and kept (a shorter video)
            }
            let t = i as f64 / args.fps;
            let done = match frame.and_then(|f| {
                started.push_back(i);
                adapter.submit_owned(f, t).with_context(|| format!("{}", files[i].display()))
            }) {
                Ok(done) => done,
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            };
            if let Some(display) = done {
                let index = started.pop_front().expect("a frame started for each done");
                if out_tx.send(Some((index + 1, display))).is_err() {
                    stopped = true;
                    break;
                }
                bar.inc(1);
            }
        }
        if !stopped {
            if let Some(display) = adapter.finish()? {
                let index = started.pop_front().expect("a frame started for each done");
                let _ = out_tx.send(Some((index + 1, display)));
                bar.inc(1);
            }
        }
        let _ = out_tx.send(None);
        writer.join().expect("the writer thread does not panic")
    })?;
    bar.finish_and_clear();
    let so_far = || format!("{written} of {} written to {}", crate::frames::count(files.len()), args.output.display());
    if let Some(e) = failure {
        return Err(e.context(so_far()));
    }
    if crate::interrupt::requested() {
        let msg = if written == 0 { "no frame written".to_string() } else { so_far() };
        return Err(crate::interrupt::Interrupted(msg).into());
    }
    Ok(written)
}
