//! AVIF stills for HDR displays: 10-bit 4:4:4 AV1 ([`crate::av1`], full range, BT.2020 matrix) in the HEIF container
//! written by `avif-serialize`, with its `colr` box of type `nclx` (primaries 9, transfer 16 or 18, matrix 9, full
//! range) and, for PQ, the mastering display (`mdcv`) and content light levels (`clli`).
//!
//! AVIF is not read: the pure-Rust AV1 decoders (rav1d) are ports of dav1d that expose its C interface, which this
//! workspace cannot call without `unsafe`.

use crate::av1;
use crate::error::FileErrorKind;
use crate::hdr_png::ContentLight;
use crate::transfer::Transfer;
use avif_serialize::constants::{ColorPrimaries, MatrixCoefficients, TransferCharacteristics};
use eyeadapt_model::display::HdrDisplay;
use std::io::Write;

/// rav1e's speed preset for stills, of 0-10: its fastest (on a 1 MP photograph, 10 is 8 times as fast as rav1e's
/// default 6 for a file 7% larger at the same quantizer; bench/RESULTS.md).
pub const SPEED: u8 = 10;

/// rav1e's quantizer for stills, of 0-255: on the bundled example, about 2 bits a pixel, and the luminance that
/// ffmpeg decodes within 2.1% of the PNG's (median over the pixels; 3.1% at 70, 1.7% at 20 for twice the bytes).
pub const QUANTIZER: usize = 40;

/// Encode display light (linear BT.2020 RGB in cd/m², from [`crate::hdr_png::to_display_light`]) as AVIF.
pub fn encode<W: Write>(
    out: W,
    width: usize,
    height: usize,
    light_pixels: &[[f32; 3]],
    hdr: &HdrDisplay,
    transfer: Transfer,
    light: ContentLight,
) -> Result<(), FileErrorKind> {
    let settings = av1::Settings {
        width,
        height,
        transfer,
        subsampled: false,
        full_range: true,
        speed: SPEED,
        quantizer: QUANTIZER,
        fps: None,
        metadata: None,
    };
    let mut encoder = av1::Encoder::new(settings)?;
    encoder.send(light_pixels)?;
    encoder.flush();
    let mut data = Vec::new();
    while let Some(packet) = encoder.receive()? {
        data.extend_from_slice(&packet.data);
    }
    let mut aviffy = avif_serialize::Aviffy::new();
    aviffy
        .set_color_primaries(ColorPrimaries::Bt2020)
        .set_transfer_characteristics(match transfer {
            Transfer::Pq => TransferCharacteristics::Smpte2084,
            Transfer::Hlg => TransferCharacteristics::Hlg,
        })
        .set_matrix_coefficients(MatrixCoefficients::Bt2020Ncl)
        .set_full_color_range(true)
        .set_chroma_subsampling((false, false));
    if transfer == Transfer::Pq {
        let p = hdr.primaries();
        let xy = |[x, y]: [f64; 2]| ((x * 50_000.0).round() as u16, (y * 50_000.0).round() as u16);
        let units = |v: f32| (f64::from(v) * 1e4).round() as u32;
        let nits = |v: f32| v.round().clamp(0.0, 65535.0) as u16;
        // ST 2086 order: green, blue, red.
        aviffy
            .set_mastering_display([xy(p.green), xy(p.blue), xy(p.red)], xy(p.white), units(hdr.display.peak), 0)
            .set_content_light_level(nits(light.max_cll), nits(light.max_fall));
    }
    aviffy.write(out, &data, None, width as u32, height as u32, 10)?;
    Ok(())
}
