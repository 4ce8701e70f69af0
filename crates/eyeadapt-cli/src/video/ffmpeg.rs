//! The ffmpeg encoder: an `ffmpeg` child fed raw RGB frames (of even size) on a pipe, x264 at CRF 18, 8-bit (yuv420p) or 10-bit
//! (yuv420p10le). The child runs in a process group of its own, so a Ctrl-C at the terminal reaches only eyeadapt,
//! which then closes the pipe and lets ffmpeg finish the frames it has.

use anyhow::{anyhow, bail, Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

/// Whether `ffmpeg` runs (it is on the PATH and starts).
pub fn available() -> bool {
    Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-version"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// An ffmpeg process encoding frames into a temporary file.
pub struct Ffmpeg {
    child: Option<Child>,
    stdin: Option<ChildStdin>,
    temp: PathBuf,
    ten_bit: bool,
}

impl Ffmpeg {
    /// Start ffmpeg writing `temp`, for `width` × `height` frames (both even) at `fps`, with x264 `preset`.
    pub fn start(temp: PathBuf, width: usize, height: usize, fps: f64, ten_bit: bool, preset: &str) -> Result<Self> {
        let (input_format, output_format) = if ten_bit { ("rgb48le", "yuv420p10le") } else { ("rgb24", "yuv420p") };
        // swscale's default matrix is BT.601, which the tags below would misdescribe: convert with BT.709's.
        let filter = format!("scale=out_color_matrix=bt709:out_range=tv,format={output_format}");
        let mut command = Command::new("ffmpeg");
        command
            .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y", "-f", "rawvideo", "-pix_fmt", input_format])
            .args(["-s", &format!("{width}x{height}"), "-framerate", &format!("{fps}"), "-i", "-"])
            .args(["-vf", &filter, "-c:v", "libx264", "-preset", preset, "-crf", "18"])
            .args(["-colorspace", "bt709", "-color_primaries", "bt709", "-color_range", "tv"])
            .args(["-color_trc", "iec61966-2-1", "-movflags", "+faststart"])
            .arg(&temp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        #[cfg(unix)]
        std::os::unix::process::CommandExt::process_group(&mut command, 0);
        let mut child = command.spawn().map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                anyhow!("ffmpeg not found on the PATH (Debian: apt-get install ffmpeg)")
            } else {
                anyhow!("cannot start ffmpeg: {e}")
            }
        })?;
        let stdin = child.stdin.take();
        Ok(Self { child: Some(child), stdin, temp, ten_bit })
    }

    /// Whether ffmpeg reads 16-bit samples (for 10-bit output).
    pub fn ten_bit(&self) -> bool {
        self.ten_bit
    }

    /// Send one frame: RGB samples, 8-bit, or 16-bit little-endian for 10-bit output.
    pub fn push(&mut self, samples: &[u8]) -> Result<()> {
        let stdin = self.stdin.as_mut().context("ffmpeg's input is closed")?;
        if stdin.write_all(samples).is_err() {
            return Err(self.wait().err().unwrap_or_else(|| anyhow!("ffmpeg stopped reading")));
        }
        Ok(())
    }

    /// Close ffmpeg's input and wait for it; the error carries what ffmpeg said.
    fn wait(&mut self) -> Result<()> {
        self.stdin = None;
        let child = self.child.take().context("ffmpeg has finished already")?;
        let out = child.wait_with_output().context("waiting for ffmpeg")?;
        if !out.status.success() {
            let said = String::from_utf8_lossy(&out.stderr);
            match said.trim() {
                "" => bail!("ffmpeg failed ({})", out.status),
                said => bail!("ffmpeg failed ({}): {said}", out.status),
            }
        }
        Ok(())
    }

    /// Close the input, wait for ffmpeg, and move the video to `target`.
    pub fn finish(mut self, target: &Path) -> Result<()> {
        self.wait()?;
        std::fs::rename(&self.temp, target).context("cannot move the video into place")
    }
}

impl Drop for Ffmpeg {
    /// An unfinished video is abandoned: ffmpeg is stopped and its temporary file removed.
    fn drop(&mut self) {
        self.stdin = None;
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        let _ = std::fs::remove_file(&self.temp);
    }
}
