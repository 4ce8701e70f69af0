//! AV1 for HDR pictures: display light (linear BT.2020, cd/m²) to 10-bit Y'CbCr through PQ or HLG, encoded by
//! `rav1e` (pure Rust, BSD-2-Clause). Used by the AVIF writer ([`crate::avif`]) and by the embedded HDR video encoder
//! of the command line.
//!
//! The signal: R'G'B' = the transfer function of each channel; Y' = 0.2627 R' + 0.6780 G' + 0.0593 B',
//! Cb = (B' - Y') / 1.8814, Cr = (R' - Y') / 1.4746 (BT.2020 non-constant luminance, BT.2100 Table 6); 10-bit codes
//! in full range (`1023 Y'`, `512 + 1023 C`) or narrow range (`64 + 876 Y'`, `512 + 896 C`, BT.2100 Table 9). For
//! 4:2:0 the chroma is that of the mean R'G'B' of each 2×2 block (centred siting).

use crate::error::{invalid, FileErrorKind};
use crate::hdr_png::ContentLight;
use crate::transfer::Transfer;
use eyeadapt_model::colour::Chromaticities;
use rav1e::color::{
    ChromaSamplePosition, ChromaSampling, ChromaticityPoint, ColorDescription, ColorPrimaries, ContentLight as Cll,
    MasteringDisplay, MatrixCoefficients, PixelRange, TransferCharacteristics,
};
use rav1e::prelude::{Config, Context, EncoderConfig, EncoderStatus, FrameType, Rational, SpeedSettings};
use rayon::prelude::*;

/// BT.2020 luma weights of R', G', B' (BT.2100 Table 6).
const KR: f32 = crate::transfer::LUMA_2020[0] as f32;
const KB: f32 = crate::transfer::LUMA_2020[2] as f32;
const KG: f32 = 1.0 - KR - KB;

/// What to encode and how.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// Width of the frames, pixels (even for 4:2:0).
    pub width: usize,
    /// Height of the frames, pixels (even for 4:2:0).
    pub height: usize,
    /// The transfer function of the signal.
    pub transfer: Transfer,
    /// 4:2:0 chroma (video) instead of 4:4:4 (stills).
    pub subsampled: bool,
    /// Full-range codes (stills) instead of narrow range (video).
    pub full_range: bool,
    /// rav1e's speed preset, 0 (slowest) to 10.
    pub speed: u8,
    /// rav1e's quantizer, 0 (lossless) to 255.
    pub quantizer: usize,
    /// Frames per second of a video; `None` for a still picture.
    pub fps: Option<f64>,
    /// The mastering display (primaries, peak cd/m²) and content light levels, written into the bitstream as
    /// metadata OBUs (video; AVIF carries them as boxes instead).
    pub metadata: Option<(Chromaticities, f32, ContentLight)>,
}

/// An encoded temporal unit.
pub struct Packet {
    /// The OBUs.
    pub data: Vec<u8>,
    /// A key frame, where decoding may start.
    pub key: bool,
}

/// A rav1e encoder of 10-bit frames.
pub struct Encoder {
    context: Context<u16>,
    settings: Settings,
}

fn rav1e_error(e: impl std::fmt::Display) -> FileErrorKind {
    FileErrorKind::Io(std::io::Error::other(format!("AV1 encoder (rav1e): {e}")))
}

/// A chromaticity of AV1's HDR_MDCV metadata: 0.16 fixed point (AV1 spec, 6.7.4), not ST 2086's 0.00002 units.
fn point([x, y]: [f64; 2]) -> ChromaticityPoint {
    ChromaticityPoint { x: (x * 65536.0).round() as u16, y: (y * 65536.0).round() as u16 }
}

impl Encoder {
    /// Start an encoder.
    pub fn new(s: Settings) -> Result<Self, FileErrorKind> {
        // The time base is the duration of a frame, in seconds: 1000 / (1000 fps) keeps frame rates given to three
        // decimals exact.
        let (num, den) = match s.fps {
            Some(fps) => (1000, (fps * 1000.0).round().max(1.0) as u64),
            None => (1, 1),
        };
        let mut speed_settings = SpeedSettings::from_preset(s.speed);
        if s.fps.is_none() {
            speed_settings.scene_detection_mode = rav1e::prelude::SceneDetectionSpeed::None;
        }
        let config = EncoderConfig {
            width: s.width,
            height: s.height,
            time_base: Rational::new(num, den),
            bit_depth: 10,
            chroma_sampling: if s.subsampled { ChromaSampling::Cs420 } else { ChromaSampling::Cs444 },
            chroma_sample_position: ChromaSamplePosition::Unknown,
            pixel_range: if s.full_range { PixelRange::Full } else { PixelRange::Limited },
            color_description: Some(ColorDescription {
                color_primaries: ColorPrimaries::BT2020,
                transfer_characteristics: match s.transfer {
                    Transfer::Pq => TransferCharacteristics::SMPTE2084,
                    Transfer::Hlg => TransferCharacteristics::HLG,
                },
                matrix_coefficients: MatrixCoefficients::BT2020NCL,
            }),
            mastering_display: s.metadata.map(|(p, peak, _)| MasteringDisplay {
                primaries: [point(p.red), point(p.green), point(p.blue)],
                white_point: point(p.white),
                max_luminance: (f64::from(peak) * 256.0).round() as u32, // 24.8 fixed point, cd/m²
                min_luminance: 0,                                        // 18.14 fixed point
            }),
            content_light: s.metadata.map(|(_, _, l)| Cll {
                max_content_light_level: l.max_cll.round().clamp(0.0, 65535.0) as u16,
                max_frame_average_light_level: l.max_fall.round().clamp(0.0, 65535.0) as u16,
            }),
            still_picture: s.fps.is_none(),
            quantizer: s.quantizer,
            min_quantizer: if s.fps.is_none() { s.quantizer as u8 } else { 0 },
            // Tiles let rav1e use every thread on one frame.
            tiles: rayon::current_num_threads().min((s.width * s.height / (256 * 256)).max(1)),
            speed_settings,
            ..EncoderConfig::with_speed_preset(s.speed)
        };
        // rav1e asserts (panics) on some configurations it does not refuse, such as tilings that very high frame
        // rates would need: an error about the output, not a crash.
        let config = Config::new().with_encoder_config(config);
        let context = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| config.new_context()))
            .map_err(|_| {
                let rate = s.fps.map(|f| format!(" at {f} frames/s")).unwrap_or_default();
                rav1e_error(format!("cannot encode {}x{}{rate}", s.width, s.height))
            })?
            .map_err(rav1e_error)?;
        Ok(Self { context, settings: s })
    }

    /// Encode one frame of display light (linear BT.2020 RGB, cd/m², `width` × `height` row by row).
    pub fn send(&mut self, light: &[[f32; 3]]) -> Result<(), FileErrorKind> {
        let s = self.settings;
        if light.len() != s.width * s.height {
            return Err(invalid(format!("a frame of {} pixels, not {}x{}", light.len(), s.width, s.height)));
        }
        let signal: Vec<[f32; 3]> = light.par_iter().with_min_len(4096).map(|&p| s.transfer.encode(p)).collect();
        let (y, cb, cr) = ycbcr(&signal, s.width, s.height, s.subsampled, s.full_range);
        let mut frame = self.context.new_frame();
        let chroma_width = if s.subsampled { s.width / 2 } else { s.width };
        for (plane, (samples, width)) in
            frame.planes.iter_mut().zip([(&y, s.width), (&cb, chroma_width), (&cr, chroma_width)])
        {
            let mut slice = plane.mut_slice(Default::default());
            for (row, source) in slice.rows_iter_mut().zip(samples.chunks_exact(width)) {
                row[..width].copy_from_slice(source);
            }
        }
        self.context.send_frame(frame).map_err(rav1e_error)
    }

    /// The 4-byte header of the `av1C` box (profile, level, bit depth, chroma subsampling) of this stream.
    pub fn av1c(&self) -> [u8; 4] {
        let h = self.context.container_sequence_header();
        std::array::from_fn(|i| h.get(i).copied().unwrap_or(0))
    }

    /// Signal the end of the frames.
    pub fn flush(&mut self) {
        self.context.flush();
    }

    /// The next encoded temporal unit, if one is ready (`None`: send another frame, or all are out after
    /// [`Encoder::flush`]).
    pub fn receive(&mut self) -> Result<Option<Packet>, FileErrorKind> {
        loop {
            match self.context.receive_packet() {
                Ok(p) => return Ok(Some(Packet { data: p.data, key: p.frame_type == FrameType::KEY })),
                Err(EncoderStatus::Encoded) => continue,
                Err(EncoderStatus::NeedMoreData | EncoderStatus::LimitReached) => return Ok(None),
                Err(e) => return Err(rav1e_error(e)),
            }
        }
    }
}

/// 10-bit Y', Cb, Cr planes of R'G'B' signals (see the module doc).
pub fn ycbcr(
    signal: &[[f32; 3]],
    width: usize,
    height: usize,
    subsampled: bool,
    full_range: bool,
) -> (Vec<u16>, Vec<u16>, Vec<u16>) {
    let (y_scale, y_offset, c_scale) = if full_range { (1023.0, 0.0, 1023.0) } else { (876.0, 64.0, 896.0) };
    let code = |v: f32| (v + 0.5).clamp(0.0, 1023.0) as u16;
    let luma = |p: [f32; 3]| KR * p[0] + KG * p[1] + KB * p[2];
    let chroma = |p: [f32; 3]| {
        let e_y = luma(p);
        let cb = (p[2] - e_y) / (2.0 * (1.0 - KB));
        let cr = (p[0] - e_y) / (2.0 * (1.0 - KR));
        (code(512.0 + c_scale * cb), code(512.0 + c_scale * cr))
    };
    let y: Vec<u16> = signal.par_iter().with_min_len(4096).map(|&p| code(y_offset + y_scale * luma(p))).collect();
    let (cb, cr) = if subsampled {
        let (half_w, half_h) = (width / 2, height / 2);
        (0..half_w * half_h)
            .into_par_iter()
            .with_min_len(2048)
            .map(|i| {
                let (x, row) = (2 * (i % half_w), 2 * (i / half_w));
                let mut mean = [0.0f32; 3];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = signal[(row + dy) * width + x + dx];
                    (0..3).for_each(|c| mean[c] += 0.25 * p[c]);
                }
                chroma(mean)
            })
            .unzip()
    } else {
        signal.par_iter().with_min_len(4096).map(|&p| chroma(p)).unzip()
    };
    (y, cb, cr)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bt2020_codes_by_hand() {
        // White (signal 1): Y' = 1, C = 0; black: Y' = 0. Full range: 1023 / 512; narrow: 940, 64 / 512.
        let grey = |s: f32, full| ycbcr(&[[s; 3]; 4], 2, 2, true, full);
        assert_eq!(grey(1.0, true), (vec![1023; 4], vec![512], vec![512]));
        assert_eq!(grey(1.0, false), (vec![940; 4], vec![512], vec![512]));
        assert_eq!(grey(0.0, false), (vec![64; 4], vec![512], vec![512]));
        // Pure red R' = 1: Y' = 0.2627, Cr = 0.7373 / 1.4746 = 0.5 (the top), Cb = -0.2627 / 1.8814 = -0.1396.
        let (y, cb, cr) = ycbcr(&[[1.0, 0.0, 0.0]], 1, 1, false, false);
        assert_eq!((y[0], cb[0], cr[0]), (294, 387, 960));
    }

    #[test]
    fn a_still_encodes_to_one_key_frame() {
        let (w, h) = (64, 48);
        let light: Vec<[f32; 3]> = (0..w * h).map(|i| [(i % w) as f32 * 10.0, (i / w) as f32 * 5.0, 50.0]).collect();
        let settings = Settings {
            width: w,
            height: h,
            transfer: Transfer::Pq,
            subsampled: false,
            full_range: true,
            speed: 10,
            quantizer: 60,
            fps: None,
            metadata: None,
        };
        let mut e = Encoder::new(settings).unwrap();
        e.send(&light).unwrap();
        e.flush();
        let packet = e.receive().unwrap().expect("one packet");
        assert!(packet.key && !packet.data.is_empty());
        assert!(e.receive().unwrap().is_none());
    }
}
