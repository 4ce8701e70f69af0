//! OpenEXR through the `exr` crate: every compression it decodes, scanline and tiled (largest mip level), RGB(A)
//! and Y-only parts, multi-part files (the first RGB part, or one by name), data window within the display window;
//! and a half-float writer for display-linear output and adaptation maps.

use crate::error::{invalid, ErrorKind};
use crate::limits::Limits;
use exr::prelude::*;
use eyeadapt_model::colour::Chromaticities;
use std::io::{Seek, Write};
use std::path::Path;

/// Which window the decoded frame covers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Crop {
    /// The display window; pixels outside the data window are black (OpenEXR's meaning of the two windows).
    #[default]
    Display,
    /// The data window only.
    Data,
}

/// A window of an OpenEXR image: x, y of the top-left pixel, width, height.
pub type Window = (i32, i32, usize, usize);

/// A decoded OpenEXR part: pixels in file units, top row first.
#[derive(Debug)]
pub struct Exr {
    /// Width in pixels of the chosen window.
    pub width: usize,
    /// Height in pixels of the chosen window.
    pub height: usize,
    /// Linear RGB (grey replicated for Y-only parts), row-major.
    pub pixels: Vec<[f32; 3]>,
    /// `chromaticities` attribute, if present and valid.
    pub chromaticities: Option<Chromaticities>,
    /// `whiteLuminance` attribute (cd/m² of RGB 1,1,1).
    pub white_luminance: Option<f32>,
    /// Compression of the part read.
    pub compression: String,
    /// Whether that part is tiled.
    pub tiled: bool,
    /// Channels of the part read, in file order.
    pub channels: Vec<String>,
    /// The channels used as R, G, B (or Y).
    pub used: Vec<String>,
    /// Names of all parts (`""` where a part has no name).
    pub parts: Vec<String>,
    /// Index of the part read.
    pub part: usize,
    /// Data window (x, y, width, height).
    pub data_window: Window,
    /// Display window (x, y, width, height).
    pub display_window: Window,
}

fn exr_error(e: exr::error::Error) -> ErrorKind {
    match e {
        exr::error::Error::NotSupported(what) => ErrorKind::Unsupported(format!("OpenEXR {what}")),
        exr::error::Error::Io(io) if io.kind() != std::io::ErrorKind::UnexpectedEof => ErrorKind::Io(io),
        other => invalid(format!("OpenEXR: {other}")),
    }
}

/// The channel names to use as R, G, B (or a lone Y): unprefixed first, else the first `prefix.R/G/B` group.
fn pick_channels(names: &[String]) -> Option<Vec<String>> {
    let has = |n: &str| names.iter().any(|c| c == n);
    if has("R") && has("G") && has("B") {
        return Some(vec!["R".into(), "G".into(), "B".into()]);
    }
    for c in names {
        if let Some(prefix) = c.strip_suffix(".R") {
            let group = ["R", "G", "B"].map(|s| format!("{prefix}.{s}"));
            if group.iter().all(|g| has(g)) {
                return Some(group.to_vec());
            }
        }
    }
    if has("Y") {
        return Some(vec!["Y".into()]);
    }
    names.iter().find(|c| c.ends_with(".Y")).map(|c| vec![c.clone()])
}

/// Decode one part of an OpenEXR file: `part` by name, else the first part with RGB or Y channels.
pub fn decode(path: &Path, part: Option<&str>, crop: Crop, limits: &Limits) -> std::result::Result<Exr, ErrorKind> {
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(exr_error)?;
    let names =
        |h: &exr::meta::header::Header| -> Vec<String> { h.channels.list.iter().map(|c| c.name.to_string()).collect() };
    let parts: Vec<String> = meta
        .headers
        .iter()
        .map(|h| h.own_attributes.layer_name.as_ref().map(|t| t.to_string()).unwrap_or_default())
        .collect();
    let index = match part {
        Some(p) => parts
            .iter()
            .position(|n| n == p)
            .ok_or_else(|| invalid(format!("no part named '{p}' (parts: {})", parts.join(", "))))?,
        None => meta
            .headers
            .iter()
            .position(|h| !h.deep && pick_channels(&names(h)).is_some())
            .ok_or_else(|| ErrorKind::Unsupported("no part with R, G, B or Y channels".into()))?,
    };
    let header = &meta.headers[index];
    if header.deep {
        return Err(ErrorKind::Unsupported("deep data".into()));
    }
    let channels = names(header);
    let used = pick_channels(&channels)
        .ok_or_else(|| ErrorKind::Unsupported(format!("part has no R, G, B or Y channels ({})", channels.join(","))))?;
    if header.channels.list.iter().any(|c| c.sampling != Vec2(1, 1)) {
        return Err(ErrorKind::Unsupported("luminance/chroma images (subsampled RY/BY channels)".into()));
    }
    for h in meta.headers.iter() {
        limits.check(h.layer_size.width(), h.layer_size.height(), h.channels.list.len())?;
    }
    let dw = header.shared_attributes.display_window;
    limits.check(dw.size.width(), dw.size.height(), 3)?;
    if meta.headers.iter().any(|h| h.deep) {
        return Err(ErrorKind::Unsupported("multi-part files with deep parts".into()));
    }

    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .map_err(exr_error)?;
    let layer = image.layer_data.get(index).ok_or_else(|| invalid("part missing after decoding"))?;
    let (lw, lh) = (layer.size.width(), layer.size.height());
    let origin = layer.attributes.layer_position;
    let samples: Vec<Vec<f32>> = used
        .iter()
        .map(|n| {
            layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == *n)
                .map(|c| c.sample_data.values_as_f32().collect::<Vec<f32>>())
                .ok_or_else(|| invalid(format!("channel {n} missing after decoding")))
        })
        .collect::<std::result::Result<_, _>>()?;
    if samples.iter().any(|s| s.len() != lw * lh) {
        return Err(invalid("channel sample count does not match the data window"));
    }
    let sample = |i: usize| -> [f32; 3] {
        if samples.len() == 3 {
            [samples[0][i], samples[1][i], samples[2][i]]
        } else {
            [samples[0][i]; 3]
        }
    };
    let display_window = (dw.position.x(), dw.position.y(), dw.size.width(), dw.size.height());
    let data_window = (origin.x(), origin.y(), lw, lh);
    let (width, height, pixels) = match crop {
        Crop::Data => (lw, lh, (0..lw * lh).map(sample).collect()),
        Crop::Display => {
            let (dx, dy, w, h) = display_window;
            if w == 0 || h == 0 {
                return Err(invalid("empty display window"));
            }
            let mut px = vec![[0.0f32; 3]; w * h];
            for y in 0..lh {
                let ty = i64::from(origin.y()) + y as i64 - i64::from(dy);
                if !(0..h as i64).contains(&ty) {
                    continue;
                }
                for x in 0..lw {
                    let tx = i64::from(origin.x()) + x as i64 - i64::from(dx);
                    if (0..w as i64).contains(&tx) {
                        px[ty as usize * w + tx as usize] = sample(y * lw + x);
                    }
                }
            }
            (w, h, px)
        }
    };
    let chromaticities = image.attributes.chromaticities.map(|c| Chromaticities {
        red: [c.red.x().into(), c.red.y().into()],
        green: [c.green.x().into(), c.green.y().into()],
        blue: [c.blue.x().into(), c.blue.y().into()],
        white: [c.white.x().into(), c.white.y().into()],
    });
    Ok(Exr {
        width,
        height,
        pixels,
        chromaticities: chromaticities.filter(Chromaticities::is_valid),
        white_luminance: layer.attributes.white_luminance,
        compression: layer.encoding.compression.to_string(),
        tiled: matches!(layer.encoding.blocks, Blocks::Tiles(_)),
        channels,
        used,
        parts,
        part: index,
        data_window,
        display_window,
    })
}

/// Write named f32 channels (each `width * height` long) as one ZIP-compressed part, samples stored as `half`
/// when `half` is set (display output), else as f32 (adaptation maps).
pub fn encode<W: Write + Seek>(
    out: W,
    width: usize,
    height: usize,
    channels: Vec<(&str, Vec<f32>)>,
    half: bool,
    white_luminance: Option<f32>,
) -> std::result::Result<(), ErrorKind> {
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
        .into_iter()
        .map(|(name, v)| {
            let data =
                if half { FlatSamples::F16(v.into_iter().map(f16::from_f32).collect()) } else { FlatSamples::F32(v) };
            AnyChannel::new(name, data)
        })
        .collect();
    let attributes = LayerAttributes { white_luminance, ..LayerAttributes::default() };
    let layer = Layer::new((width, height), attributes, Encoding::SMALL_LOSSLESS, AnyChannels::sort(list));
    Image::from_layer(layer).write().non_parallel().to_buffered(out).map_err(exr_error)
}
