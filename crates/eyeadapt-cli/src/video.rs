//! Video output: display frames to H.264, written under a temporary name beside the target (`.eyeadapt-PID-NAME`)
//! and moved into place when complete, so a failed or interrupted run never leaves half a video under the target's
//! name. Memory is one frame's: no raw frame is kept after it is encoded.
//!
//! Two encoders, chosen by `--encoder`:
//! - `embedded`: OpenH264 compiled into the binary ([`h264`]), muxed by the `mp4` crate ([`muxer`]): 8-bit 4:2:0
//!   H.264 (constrained baseline) in .mp4, the index before the data. Needs nothing installed.
//! - `ffmpeg`: an `ffmpeg` child fed raw RGB on a pipe ([`ffmpeg`]): x264 at CRF 18 with a `--preset`, 8- or
//!   10-bit, in .mp4, .mkv or .mov. Needs ffmpeg on the PATH.
//!
//! `auto` (the default) is the embedded encoder unless the request needs what only ffmpeg does: 10-bit
//! (`--depth 10`), a .mkv or .mov container, or an x264 `--preset`. [`plan`] settles the choice, and checks that
//! ffmpeg is there when it is needed, before any frame is computed.
//!
//! Both tag the video as BT.709 primaries and matrix, limited range, sRGB transfer (the frames are sRGB-encoded), and
//! pad an odd width or height to even by repeating the last column or row.
//!
//! For an HDR display (`--hdr`), the video is 10-bit BT.2020 with PQ (HDR10) or HLG: `ffmpeg` writes HEVC by x265
//! where it is on the PATH (`auto`); else, or with `--encoder embedded`, AV1 by rav1e ([`eyeadapt_io::av1`]) in .mp4
//! ([`av1mp4`]), which needs nothing installed.

mod av1mp4;
mod ffmpeg;
mod h264;
mod h264mp4;
mod mp4_file;

use crate::args::EncoderArg;
use crate::usage::Usage;
use anyhow::{bail, Context, Result};
use eyeadapt_io::sdr::{quantize16, quantize8};
use eyeadapt_io::Transfer;
use eyeadapt_model::display::{DisplayViewer, HdrDisplay};
use eyeadapt_model::Frame;
use std::path::{Path, PathBuf};

/// The containers written, for messages.
pub const CONTAINERS: &str = ".mp4, .mkv or .mov";

/// The lower-case extension of a path that names a video container this writer produces.
fn container(path: &Path) -> Option<&'static str> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("mp4") => Some("mp4"),
        Some("mkv") => Some("mkv"),
        Some("mov") => Some("mov"),
        _ => None,
    }
}

/// Whether a path names a video container this writer produces.
pub fn is_video(path: &Path) -> bool {
    container(path).is_some()
}

/// What a command asks of its video.
#[derive(Clone, Copy, Debug)]
pub struct Request<'a> {
    /// `--encoder`.
    pub encoder: EncoderArg,
    /// 10 bits per channel (`--depth 10`).
    pub ten_bit: bool,
    /// An x264 (x265 for HDR) preset given on the command line.
    pub preset: Option<&'a str>,
    /// The HDR display and transfer function of `--hdr`.
    pub hdr: Option<(HdrDisplay, Transfer)>,
}

/// rav1e's speed preset for HDR video: its fastest, 10.
pub const AV1_SPEED: u8 = 10;

/// rav1e's quantizer for HDR video, of 0-255.
pub const AV1_QUANTIZER: usize = 60;

/// The x264 preset when none is given.
pub const DEFAULT_PRESET: &str = "veryfast";

/// Which encoder writes the video.
#[derive(Clone, Debug, PartialEq)]
enum Encoder {
    Embedded,
    /// rav1e, for an HDR display.
    EmbeddedAv1 {
        hdr: HdrDisplay,
        transfer: Transfer,
    },
    Ffmpeg {
        format: ffmpeg::Format,
        preset: String,
    },
}

/// A video output, checked: its container, its encoder, and that the encoder is there.
#[derive(Clone, Debug)]
pub struct VideoPlan {
    target: PathBuf,
    fps: f64,
    encoder: Encoder,
    hdr: Option<HdrDisplay>,
}

/// Check a video output and choose its encoder, before any frame is computed. Every refusal is a usage error: an
/// unknown container, a request the embedded encoder cannot meet when it was asked for, or ffmpeg needed but not on
/// the PATH.
pub fn plan(target: &Path, fps: f64, request: Request<'_>) -> std::result::Result<VideoPlan, Usage> {
    let Some(ext) = container(target) else {
        return Err(Usage(format!("{}: unknown video container (use {CONTAINERS})", target.display())));
    };
    let mut needs = Vec::new();
    if request.ten_bit && request.hdr.is_none() {
        needs.push("10-bit video (--depth 10)".to_string());
    }
    if ext != "mp4" {
        needs.push(format!("the .{ext} container"));
    }
    if let Some(p) = request.preset {
        let coder = if request.hdr.is_some() { "x265" } else { "x264" };
        needs.push(format!("an {coder} preset (--preset {p})"));
    }
    let needs_what = match needs.len() {
        1 => format!("{} needs", needs[0]),
        _ => format!("{} need", needs.join(" and ")),
    };
    let embedded_writes = if request.hdr.is_some() { "10-bit HDR AV1 in .mp4" } else { "8-bit H.264 in .mp4" };
    let use_ffmpeg = match request.encoder {
        EncoderArg::Embedded if !needs.is_empty() => {
            return Err(Usage(format!(
                "{}: the embedded encoder writes {embedded_writes}; {needs_what} --encoder ffmpeg (or auto)",
                target.display(),
            )));
        }
        EncoderArg::Embedded => false,
        EncoderArg::Ffmpeg => true,
        // HDR: x265 where ffmpeg is there (HEVC HDR10 is what televisions and Apple's devices decode in hardware).
        EncoderArg::Auto if request.hdr.is_some() => !needs.is_empty() || ffmpeg::available(),
        EncoderArg::Auto => !needs.is_empty(),
    };
    let hdr = request.hdr.map(|(h, _)| h);
    if !use_ffmpeg {
        let encoder = match request.hdr {
            Some((hdr, transfer)) => Encoder::EmbeddedAv1 { hdr, transfer },
            None => Encoder::Embedded,
        };
        return Ok(VideoPlan { target: target.to_owned(), fps, encoder, hdr });
    }
    if !ffmpeg::available() {
        let why = if request.encoder == EncoderArg::Ffmpeg {
            "--encoder ffmpeg needs ffmpeg".to_string()
        } else {
            format!("{needs_what} ffmpeg")
        };
        return Err(Usage(format!(
            "{}: {why}, which is not on the PATH: install it (Debian: apt-get install ffmpeg), or use the embedded \
             encoder, which needs nothing installed (--encoder embedded: {embedded_writes})",
            target.display()
        )));
    }
    let preset = request.preset.unwrap_or(DEFAULT_PRESET).to_owned();
    let format = match request.hdr {
        Some((hdr, transfer)) => ffmpeg::Format::Hdr { transfer, primaries: hdr.primaries(), peak: hdr.display.peak },
        None => ffmpeg::Format::Sdr { ten_bit: request.ten_bit },
    };
    Ok(VideoPlan { target: target.to_owned(), fps, encoder: Encoder::Ffmpeg { format, preset }, hdr })
}

impl VideoPlan {
    /// The encoder in words, for `-v`: "embedded H.264 (OpenH264), 8-bit", "ffmpeg x265 (preset veryfast), 10-bit PQ".
    pub fn describe(&self) -> String {
        match &self.encoder {
            Encoder::Embedded => "embedded H.264 (OpenH264), 8-bit".to_string(),
            Encoder::EmbeddedAv1 { transfer, .. } => format!("embedded AV1 (rav1e), 10-bit {}", transfer.name()),
            Encoder::Ffmpeg { format: ffmpeg::Format::Sdr { ten_bit }, preset } => {
                format!("ffmpeg x264 (preset {preset}), {}-bit", if *ten_bit { 10 } else { 8 })
            }
            Encoder::Ffmpeg { format: ffmpeg::Format::Hdr { transfer, .. }, preset } => {
                format!("ffmpeg x265 (preset {preset}), 10-bit {}", transfer.name())
            }
        }
    }

    /// The target file.
    pub fn path(&self) -> &Path {
        &self.target
    }

    /// Start writing `width` × `height` frames.
    pub fn start(&self, width: usize, height: usize) -> Result<VideoWriter> {
        let temp = temporary(&self.target, "")?;
        let (w, h) = (width + width % 2, height + height % 2);
        let backend = match &self.encoder {
            Encoder::Embedded => Backend::Embedded(Box::new(Embedded::start(temp, w, h, self.fps)?)),
            Encoder::EmbeddedAv1 { hdr, transfer } => {
                let started = EmbeddedAv1::start(temp, w, h, self.fps, hdr, *transfer);
                Backend::Av1(Box::new(started.with_context(|| self.target.display().to_string())?))
            }
            Encoder::Ffmpeg { format, preset } => {
                Backend::Ffmpeg(ffmpeg::Ffmpeg::start(temp, w, h, self.fps, *format, preset)?)
            }
        };
        let hdr = self.hdr.zip(match &self.encoder {
            Encoder::EmbeddedAv1 { transfer, .. } => Some(*transfer),
            Encoder::Ffmpeg { format: ffmpeg::Format::Hdr { transfer, .. }, .. } => Some(*transfer),
            _ => None,
        });
        Ok(VideoWriter { backend, target: self.target.clone(), size: (width, height), frames: 0, hdr })
    }
}

/// A temporary file beside `target`, named `.eyeadapt-PID-STEM{tag}.EXT`; its folder is created if missing.
fn temporary(target: &Path, tag: &str) -> Result<PathBuf> {
    let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if let Err(e) = std::fs::create_dir_all(dir) {
        bail!("{}: cannot create the folder: {e}", dir.display());
    }
    let ext = target.extension().and_then(|e| e.to_str()).unwrap_or("mp4");
    let stem = target.file_stem().and_then(|s| s.to_str()).unwrap_or("video");
    Ok(dir.join(format!(".eyeadapt-{}-{stem}{tag}.{ext}", std::process::id())))
}

/// RGB samples of a `width` × `height` image, padded to even size by repeating the last column and row (4:2:0
/// chroma covers two by two pixels).
fn pad_even<T: Copy>(samples: Vec<T>, width: usize, height: usize) -> Vec<T> {
    if width.is_multiple_of(2) && height.is_multiple_of(2) {
        return samples;
    }
    let row = (width + width % 2) * 3;
    let mut out = Vec::with_capacity(row * (height + height % 2));
    for line in samples.chunks_exact(width * 3) {
        out.extend_from_slice(line);
        if width % 2 == 1 {
            out.extend_from_within(out.len() - 3..);
        }
    }
    if height % 2 == 1 {
        out.extend_from_within(out.len() - row..);
    }
    out
}

enum Backend {
    /// Boxed: OpenH264's state is some kilobytes.
    Embedded(Box<Embedded>),
    /// Boxed: rav1e's context, and the index.
    Av1(Box<EmbeddedAv1>),
    Ffmpeg(ffmpeg::Ffmpeg),
}

/// An I/O error about the video as one message (its own source repeats it).
fn flat(e: eyeadapt_io::FileErrorKind) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

/// The embedded HDR encoder: rav1e into an MP4 file.
struct EmbeddedAv1 {
    encoder: eyeadapt_io::av1::Encoder,
    muxer: av1mp4::Muxer,
}

impl EmbeddedAv1 {
    fn start(
        temp: PathBuf,
        width: usize,
        height: usize,
        fps: f64,
        hdr: &HdrDisplay,
        transfer: Transfer,
    ) -> Result<Self> {
        // For PQ, HDR10's metadata: the display, MaxCLL at its peak (no pixel exceeds it) and MaxFALL 0 (not known
        // before the last frame: unknown, CTA-861.3).
        let light = eyeadapt_io::hdr_png::ContentLight { max_cll: hdr.display.peak, max_fall: 0.0 };
        let settings = eyeadapt_io::av1::Settings {
            width,
            height,
            transfer,
            subsampled: true,
            full_range: false,
            speed: AV1_SPEED,
            quantizer: AV1_QUANTIZER,
            fps: Some(fps),
            metadata: (transfer == Transfer::Pq).then_some((hdr.primaries(), hdr.display.peak, light)),
        };
        let encoder = eyeadapt_io::av1::Encoder::new(settings).map_err(flat)?;
        let colour =
            av1mp4::Colour { primaries: 9, transfer: u16::from(transfer.code_point()), matrix: 9, full_range: false };
        let muxer = av1mp4::Muxer::create(temp, width, height, fps, colour, encoder.av1c())?;
        Ok(Self { encoder, muxer })
    }

    fn push(&mut self, light: &[[f32; 3]]) -> Result<()> {
        self.encoder.send(light).map_err(flat)?;
        self.drain()
    }

    fn drain(&mut self) -> Result<()> {
        while let Some(packet) = self.encoder.receive().map_err(flat)? {
            self.muxer.push(&packet.data, packet.key)?;
        }
        Ok(())
    }

    fn finish(mut self, target: &Path) -> Result<()> {
        self.encoder.flush();
        self.drain()?;
        self.muxer.finish(target)
    }
}

/// The embedded encoder: OpenH264 into an MP4 file.
struct Embedded {
    encoder: h264::H264,
    muxer: h264mp4::Muxer,
}

impl Embedded {
    fn start(temp: PathBuf, width: usize, height: usize, fps: f64) -> Result<Self> {
        let encoder = h264::H264::new(width, height, fps)?;
        Ok(Self { encoder, muxer: h264mp4::Muxer::create(temp, width, height, fps)? })
    }

    fn push(&mut self, rgb: &[u8]) -> Result<()> {
        let unit = self.encoder.encode(rgb)?;
        self.muxer.push(&unit)
    }

    fn finish(self, target: &Path) -> Result<()> {
        self.muxer.finish(target)
    }
}

/// A video being written. Dropped without [`VideoWriter::finish`] (an error elsewhere), it is abandoned: the encoder
/// is stopped and the temporary file removed.
pub struct VideoWriter {
    backend: Backend,
    target: PathBuf,
    size: (usize, usize),
    frames: usize,
    /// The HDR display and transfer function of an HDR video.
    hdr: Option<(HdrDisplay, Transfer)>,
}

impl VideoWriter {
    /// Encode one frame of display luminance (cd/m², the working space): for `display` (SDR), or for the HDR
    /// display of the plan.
    pub fn push_display(&mut self, frame: Frame, display: &DisplayViewer) -> Result<()> {
        let (w, h) = (frame.width(), frame.height());
        match self.hdr {
            Some((hdr, transfer)) => {
                let light = hdr.frame_to_hdr(frame).into_pixels();
                self.push_light(w, h, light, transfer)
            }
            None => self.push(w, h, &display.frame_to_sdr(frame)),
        }
    }

    /// Encode one frame of HDR display light (linear BT.2020, cd/m²).
    fn push_light(&mut self, width: usize, height: usize, light: Vec<[f32; 3]>, transfer: Transfer) -> Result<()> {
        self.check_size(width, height)?;
        let pushed = match &mut self.backend {
            Backend::Av1(e) => {
                let flat: Vec<f32> = pad_even(light.into_iter().flatten().collect(), width, height);
                let padded: Vec<[f32; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                e.push(&padded)
            }
            Backend::Ffmpeg(f) => {
                let samples = pad_even(eyeadapt_io::hdr_png::signal16(&light, transfer), width, height);
                f.push(&samples.into_iter().flat_map(u16::to_le_bytes).collect::<Vec<u8>>())
            }
            Backend::Embedded(_) => bail!("{}: the H.264 encoder takes SDR frames", self.target.display()),
        };
        pushed.map_err(|e| e.context(format!("{}: frame {}", self.target.display(), self.frames + 1)))?;
        self.frames += 1;
        Ok(())
    }

    fn check_size(&self, width: usize, height: usize) -> Result<()> {
        if (width, height) != self.size {
            bail!(
                "{}: frame size changed from {}x{} to {width}x{height}",
                self.target.display(),
                self.size.0,
                self.size.1
            );
        }
        Ok(())
    }

    /// Encode one frame of display-relative linear RGB in [0, 1].
    pub fn push(&mut self, width: usize, height: usize, sdr: &[[f32; 3]]) -> Result<()> {
        self.check_size(width, height)?;
        let pushed = match &mut self.backend {
            Backend::Av1(_) => bail!("{}: the AV1 encoder takes HDR frames", self.target.display()),
            Backend::Embedded(e) => e.push(&pad_even(quantize8(sdr), width, height)),
            Backend::Ffmpeg(f) if f.ten_bit() => {
                let samples = pad_even(quantize16(sdr), width, height);
                f.push(&samples.into_iter().flat_map(u16::to_le_bytes).collect::<Vec<u8>>())
            }
            Backend::Ffmpeg(f) => f.push(&pad_even(quantize8(sdr), width, height)),
        };
        pushed.map_err(|e| e.context(format!("{}: frame {}", self.target.display(), self.frames + 1)))?;
        self.frames += 1;
        Ok(())
    }

    /// Finish the video and move it into place; returns the number of frames in it.
    pub fn finish(self) -> Result<usize> {
        let target = self.target.clone();
        match self.backend {
            Backend::Embedded(e) => e.finish(&target),
            Backend::Av1(e) => e.finish(&target),
            Backend::Ffmpeg(f) => f.finish(&target),
        }
        .map_err(|e| e.context(format!("{}: finishing the video", target.display())))?;
        Ok(self.frames)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odd_sizes_are_padded_by_repeating_the_edge() {
        // 3 x 1 -> 4 x 2: the last column, then the whole row, repeated.
        let rgb: Vec<u8> = (1..=9).collect();
        let padded = pad_even(rgb, 3, 1);
        assert_eq!(padded, [1, 2, 3, 4, 5, 6, 7, 8, 9, 7, 8, 9, 1, 2, 3, 4, 5, 6, 7, 8, 9, 7, 8, 9]);
        let even: Vec<u8> = (0..24).collect();
        assert_eq!(pad_even(even.clone(), 4, 2), even);
    }
}
