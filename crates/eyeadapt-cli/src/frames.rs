//! Frame lists and frame outputs for the time-dependent commands: input files, folders and printf patterns
//! (`frame.%04d.exr`); output image patterns or a video file.

use crate::args::EncoderArg;
use crate::map::ImageKind;
use crate::video::{is_video, Request, VideoPlan, VideoWriter, CONTAINERS};
use anyhow::{bail, Context, Result};
use eyeadapt_io::{OutputFormat, Transfer};
use eyeadapt_model::display::{DisplayViewer, HdrDisplay};
use eyeadapt_model::Frame;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// `n` frames in words: "1 frame", "2 frames".
pub fn count(n: usize) -> String {
    format!("{n} frame{}", if n == 1 { "" } else { "s" })
}

/// A printf integer conversion in a file name: `%d`, `%4d`, `%04d`.
pub struct Pattern {
    prefix: String,
    suffix: String,
    width: usize,
}

impl Pattern {
    fn parse(text: &str) -> Option<Self> {
        let at = text.find('%')?;
        let rest = &text[at + 1..];
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        let after = &rest[digits.len()..];
        let suffix = after.strip_prefix('d')?;
        if suffix.contains('%') {
            return None;
        }
        Some(Self { prefix: text[..at].to_string(), suffix: suffix.to_string(), width: digits.parse().unwrap_or(0) })
    }

    fn format(&self, i: usize) -> String {
        format!("{}{:0w$}{}", self.prefix, i, self.suffix, w = self.width)
    }

    /// The number in `name`, if it matches.
    fn number(&self, name: &str) -> Option<usize> {
        let middle = name.strip_prefix(&self.prefix)?.strip_suffix(&self.suffix)?;
        (!middle.is_empty()
            && middle.chars().all(|c| c.is_ascii_digit())
            && (self.width == 0 || middle.len() >= self.width))
            .then(|| middle.parse().ok())
            .flatten()
    }
}

/// Expand the inputs of a sequence: one folder (its files, sorted by name, hidden ones skipped), one printf
/// pattern (the matching files, by number), or the files as given.
pub fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    if let [one] = inputs {
        if one.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(one)
                .with_context(|| format!("{}: cannot list the folder", one.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && !p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.')))
                .collect();
            files.sort();
            if files.is_empty() {
                bail!("{}: the folder holds no files", one.display());
            }
            return Ok(files);
        }
        let name = one.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if let Some(pattern) = Pattern::parse(&name) {
            let dir = one.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            let mut numbered: Vec<(usize, PathBuf)> = std::fs::read_dir(dir)
                .with_context(|| format!("{}: cannot list the folder", dir.display()))?
                .filter_map(|e| e.ok())
                .filter_map(|e| pattern.number(&e.file_name().to_string_lossy()).map(|n| (n, e.path())))
                .collect();
            numbered.sort();
            if numbered.is_empty() {
                bail!("{}: no file matches the pattern", one.display());
            }
            return Ok(numbered.into_iter().map(|(_, p)| p).collect());
        }
    }
    Ok(inputs.to_vec())
}

/// Where the frames of a sequence go.
pub enum FrameSink {
    /// One image per frame, named by a printf pattern.
    Images {
        /// Folder and pattern of the file names.
        dir: PathBuf,
        /// The file-name pattern.
        pattern: Pattern,
        /// What each frame is written as.
        kind: ImageKind,
    },
    /// A video, started at the first frame (its size is known then).
    Video {
        /// The file and its encoder, checked.
        plan: VideoPlan,
        /// The encoder, once started.
        writer: Option<Box<VideoWriter>>,
    },
}

impl FrameSink {
    /// The video's encoder in words ([`VideoPlan::describe`]), for a video; `None` for image frames.
    pub fn video_encoder(&self) -> Option<String> {
        match self {
            Self::Video { plan, .. } => Some(plan.describe()),
            Self::Images { .. } => None,
        }
    }

    /// The sink for `output`: a video by its extension (its encoder chosen by `encoder` and `preset`, and checked
    /// to be there), else an image pattern (which must hold a `%d`). Every error is one of usage.
    pub fn new(
        output: &Path,
        fps: f64,
        depth: Option<&str>,
        quality: Option<u8>,
        encoder: EncoderArg,
        preset: Option<&str>,
        hdr: Option<(HdrDisplay, Transfer)>,
    ) -> Result<Self> {
        if is_video(output) {
            if quality.is_some() {
                bail!("--quality is for JPEG frames, not video");
            }
            if hdr.is_some() && depth.is_some_and(|d| d != "10") {
                bail!("HDR video is 10-bit (--depth 10, or none)");
            }
            let depth = depth.unwrap_or("8");
            if depth == "16" {
                bail!("video output is 8- or 10-bit (--depth 8 or 10)");
            }
            let plan = crate::video::plan(output, fps, Request { encoder, ten_bit: depth == "10", preset, hdr })?;
            return Ok(Self::video(plan));
        }
        let name = output.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let pattern = Pattern::parse(&name).with_context(|| {
            format!("{}: give a video file ({CONTAINERS}) or an image pattern such as frame.%04d.png", output.display())
        })?;
        if depth == Some("10") {
            bail!("10-bit output is for video; PNG frames are 8- or 16-bit");
        }
        let quality_or_default = quality.unwrap_or(crate::map::DEFAULT_QUALITY);
        let format = OutputFormat::from_path(Path::new(&pattern.format(0)), depth == Some("16"), quality_or_default)
            .with_context(|| format!("{}: unknown image type (use .png .jpg .tif .exr)", output.display()))?;
        crate::map::check_format_options(output, format, depth, quality)?;
        let kind = ImageKind::of(output, format, hdr, depth)?;
        let dir = output.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_owned();
        Ok(Self::Images { dir, pattern, kind })
    }

    /// The sink for a planned video.
    pub fn video(plan: VideoPlan) -> Self {
        Self::Video { plan, writer: None }
    }

    /// The path frame `index` would be written to (images only).
    pub fn image_path(&self, index: usize) -> Option<PathBuf> {
        match self {
            Self::Images { dir, pattern, .. } => Some(dir.join(pattern.format(index))),
            Self::Video { .. } => None,
        }
    }

    /// Write frame `index` (display luminance, cd/m²).
    pub fn write(&mut self, index: usize, frame: Frame, display: &DisplayViewer) -> Result<()> {
        let (w, h) = (frame.width(), frame.height());
        match self {
            Self::Images { dir, pattern, kind } => {
                kind.write(&dir.join(pattern.format(index)), frame, display)?;
            }
            Self::Video { plan, writer } => {
                if writer.is_none() {
                    *writer = Some(Box::new(plan.start(w, h)?));
                }
                writer.as_mut().expect("started").push_display(frame, display)?;
            }
        }
        Ok(())
    }

    /// Finish the output (closes the video); returns the frames in the video, or `None` for images.
    pub fn finish(self) -> Result<Option<usize>> {
        match self {
            Self::Video { writer: Some(w), .. } => w.finish().map(Some),
            Self::Video { writer: None, .. } => Ok(Some(0)),
            Self::Images { .. } => Ok(None),
        }
    }
}

/// Seconds between progress lines when stderr is not a terminal, unless `EYEADAPT_PROGRESS_INTERVAL` says otherwise.
const PROGRESS_INTERVAL_S: f64 = 10.0;

/// Progress through `len` `things` on stderr: a bar on a terminal; elsewhere (a log, a pipe, CI) a plain line at
/// most every [`PROGRESS_INTERVAL_S`] seconds (`EYEADAPT_PROGRESS_INTERVAL`), as ffmpeg's and rsync's logs have, so
/// that a long job is seen to move.
pub struct Progress {
    bar: ProgressBar,
    things: String,
    /// Without a terminal: the interval, and when the last line was written.
    lines: Option<(std::time::Duration, std::sync::Mutex<std::time::Instant>)>,
}

impl Progress {
    /// `n` more done.
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
        let Some((every, last)) = &self.lines else { return };
        let mut last = last.lock().unwrap_or_else(|p| p.into_inner());
        if last.elapsed() < *every {
            return;
        }
        *last = std::time::Instant::now();
        let (pos, len) = (self.bar.position(), self.bar.length().unwrap_or(0));
        let left = if pos < len { format!(", about {} s left", self.bar.eta().as_secs()) } else { String::new() };
        eprintln!(
            "{pos}/{len} {} ({:.0}%), {:.1} s{left}",
            self.things,
            100.0 * pos as f64 / len.max(1) as f64,
            self.bar.elapsed().as_secs_f64()
        );
    }

    /// The work is over: the bar is cleared.
    pub fn finish_and_clear(&self) {
        self.bar.finish_and_clear();
    }
}

/// Progress through `len` `things` ([`Progress`]).
pub fn progress(len: usize, things: &str) -> Progress {
    let bar = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(len as u64);
        let template =
            format!("{{bar:40}} {{pos}}/{{len}} {things}, {{per_sec}} [{{elapsed_precise}}, ETA {{eta_precise}}]");
        bar.set_style(ProgressStyle::with_template(&template).expect("valid template"));
        bar
    } else {
        ProgressBar::with_draw_target(Some(len as u64), indicatif::ProgressDrawTarget::hidden())
    };
    let lines = (!std::io::stderr().is_terminal()).then(|| {
        let seconds = std::env::var("EYEADAPT_PROGRESS_INTERVAL")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.0)
            .unwrap_or(PROGRESS_INTERVAL_S);
        (std::time::Duration::from_secs_f64(seconds), std::sync::Mutex::new(std::time::Instant::now()))
    });
    Progress { bar, things: things.to_string(), lines }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printf_patterns() {
        let p = Pattern::parse("frame.%04d.exr").unwrap();
        assert_eq!(p.format(7), "frame.0007.exr");
        assert_eq!(p.number("frame.0012.exr"), Some(12));
        assert_eq!(p.number("frame.12.exr"), None);
        assert_eq!(p.number("frame.0012.png"), None);
        let q = Pattern::parse("f%d.png").unwrap();
        assert_eq!((q.format(3).as_str(), q.number("f120.png")), ("f3.png", Some(120)));
        assert!(Pattern::parse("plain.png").is_none() && Pattern::parse("a%s.png").is_none());
    }
}
