//! Video output through an `ffmpeg` child process fed raw RGB frames on a pipe (H.264, 8- or 10-bit, sRGB/BT.709
//! tags). The file is written under a temporary name beside the target and renamed when ffmpeg has finished, so a
//! failed or interrupted run never leaves half a video under the target's name.

use anyhow::{bail, Context, Result};
use eyeadapt_io::sdr::{quantize16, quantize8};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

/// Whether a path names a video container this writer produces.
pub fn is_video(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(),
        Some("mp4" | "mkv" | "mov")
    )
}

/// An ffmpeg process encoding frames into a file.
pub struct VideoWriter {
    child: Option<Child>,
    stdin: Option<ChildStdin>,
    temp: PathBuf,
    target: PathBuf,
    size: (usize, usize),
    ten_bit: bool,
    buffer: Vec<u8>,
}

impl VideoWriter {
    /// Start ffmpeg for `width` × `height` frames at `fps`, 8 or 10 bits per channel, H.264 with x264 `preset`.
    pub fn start(target: &Path, width: usize, height: usize, fps: f64, ten_bit: bool, preset: &str) -> Result<Self> {
        let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", dir.display()))?;
        let ext = target.extension().and_then(|e| e.to_str()).unwrap_or("mp4");
        let temp = dir.join(format!(
            ".eyeadapt-{}-{}.{ext}",
            std::process::id(),
            target.file_stem().and_then(|s| s.to_str()).unwrap_or("video")
        ));
        let (input_format, output_format) = if ten_bit { ("rgb48le", "yuv420p10le") } else { ("rgb24", "yuv420p") };
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", input_format])
            .args(["-s", &format!("{width}x{height}"), "-framerate", &format!("{fps}"), "-i", "-"])
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-preset", preset, "-crf", "18"])
            .args(["-pix_fmt", output_format, "-colorspace", "bt709", "-color_primaries", "bt709"])
            .args(["-color_trc", "iec61966-2-1", "-movflags", "+faststart"])
            .arg(&temp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                if e.kind() == std::io::ErrorKind::NotFound {
                    anyhow::anyhow!(
                        "ffmpeg not found: video output needs it on the PATH (Debian: apt-get install ffmpeg)"
                    )
                } else {
                    anyhow::anyhow!("cannot start ffmpeg: {e}")
                }
            })?;
        let stdin = child.stdin.take();
        Ok(Self {
            child: Some(child),
            stdin,
            temp,
            target: target.to_owned(),
            size: (width, height),
            ten_bit,
            buffer: Vec::new(),
        })
    }

    /// Encode one frame of display-relative linear RGB in [0, 1].
    pub fn push(&mut self, width: usize, height: usize, sdr: &[[f32; 3]]) -> Result<()> {
        if (width, height) != self.size {
            bail!(
                "{}: frame size changed from {}x{} to {width}x{height}",
                self.target.display(),
                self.size.0,
                self.size.1
            );
        }
        self.buffer.clear();
        if self.ten_bit {
            self.buffer.extend(quantize16(sdr).into_iter().flat_map(u16::to_le_bytes));
        } else {
            self.buffer.extend(quantize8(sdr));
        }
        let stdin = self.stdin.as_mut().context("ffmpeg input closed")?;
        if stdin.write_all(&self.buffer).is_err() {
            return Err(self.failure());
        }
        Ok(())
    }

    /// Close ffmpeg's input and wait for it; the error carries what ffmpeg said.
    fn wait(&mut self) -> Result<()> {
        self.stdin = None;
        let child = self.child.take().context("ffmpeg already finished")?;
        let out = child.wait_with_output().context("waiting for ffmpeg")?;
        if !out.status.success() {
            bail!("{}: ffmpeg failed: {}", self.target.display(), String::from_utf8_lossy(&out.stderr).trim());
        }
        Ok(())
    }

    fn failure(&mut self) -> anyhow::Error {
        let e =
            self.wait().err().unwrap_or_else(|| anyhow::anyhow!("{}: ffmpeg stopped reading", self.target.display()));
        let _ = std::fs::remove_file(&self.temp);
        e
    }

    /// Close the input, wait for ffmpeg, and move the video into place.
    pub fn finish(mut self) -> Result<()> {
        if let Err(e) = self.wait() {
            let _ = std::fs::remove_file(&self.temp);
            return Err(e);
        }
        std::fs::rename(&self.temp, &self.target)
            .with_context(|| format!("{}: cannot move the video into place", self.target.display()))
    }
}

impl Drop for VideoWriter {
    /// An unfinished video (an error elsewhere) is abandoned: ffmpeg is stopped and its temporary file removed.
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            self.stdin = None;
            let _ = child.kill();
            let _ = child.wait();
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}
