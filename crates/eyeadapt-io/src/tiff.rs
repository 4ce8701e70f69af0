//! TIFF reader for the HDR images photo editors write (an HDR merge saved as "32-bit TIFF"): the first image of the
//! file, with IEEE floating-point samples of 16 (half), 32 or 64 bits, RGB (extra samples such as alpha ignored) or
//! grey (BlackIsZero, replicated to RGB); stripped or tiled, chunky or planar, in either byte order, classic TIFF or
//! BigTIFF, with every compression and predictor the `tiff` crate decodes (the floating-point predictor included).
//!
//! Refused: integer samples ([`FileErrorKind::NotHdr`]: display values), SGI LogLuv (no maintained Rust decoder; the
//! message says how to convert), other photometric interpretations and the one layout the crate decodes wrongly
//! ([`FileErrorKind::Unsupported`]). Sizes are checked against [`Limits`] and the file's length before anything is
//! decoded, and the crate decodes under limits of its own set from them.

use crate::error::{invalid, not_hdr, FileErrorKind};
use crate::limits::Limits;
use std::io::Cursor;
use tiff::decoder::{ChunkType, Decoder, DecodingResult};
use tiff::tags::{CompressionMethod, Predictor, Tag};
use tiff::{TiffError, TiffUnsupportedError};

/// A decoded float TIFF: linear RGB, top row first.
#[derive(Debug)]
pub struct Tiff {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels, row-major, top row first.
    pub pixels: Vec<[f32; 3]>,
    /// The file's samples: `R`, `G`, `B` or `Y`, then `A` for alpha and `extra` for other extra samples.
    pub channels: Vec<String>,
    /// Samples, compression and layout, e.g. `32-bit float RGB, LZW with floating-point predictor, tiled 256x256`.
    pub encoding: String,
    /// The file holds an ICC profile (tag 34675), which is not interpreted.
    pub icc_profile: bool,
}

/// More raw bytes per stored byte than any codec the `tiff` crate decodes gives (LZW emits at most 4096 bytes per
/// code of at least 9 bits, about 3641:1; deflate's best is about 1032:1; PackBits 64:1): a header claiming more
/// pixels than the file could hold is refused before they are allocated.
const MAX_COMPRESSION_RATIO: u64 = 4096;

// Tags read before the `tiff` crate parses the image, which it refuses for photometric interpretations it does not
// know (LogLuv among them).
const COMPRESSION: u16 = 259;
const PHOTOMETRIC: u16 = 262;
const ICC_PROFILE: u16 = 34675;

/// Decode the first image of a TIFF held in memory.
pub fn decode(bytes: &[u8], limits: &Limits) -> Result<Tiff, FileErrorKind> {
    let tags = first_ifd(bytes).unwrap_or_default();
    let tag = |t: u16| tags.iter().find(|e| e.0 == t).and_then(|e| e.1);
    let (compression, photometric) = (tag(COMPRESSION), tag(PHOTOMETRIC));
    if matches!(compression, Some(34676 | 34677)) || matches!(photometric, Some(32844 | 32845)) {
        return Err(FileErrorKind::Unsupported(format!(
            "TIFF: SGI LogLuv encoding (compression {}, photometric {}) is not read: there is no maintained Rust \
             decoder; convert the file to OpenEXR first, e.g. `oiiotool IN.tif -o OUT.exr` or \
             `pfsin IN.tif | pfsout OUT.exr`",
            compression_name(compression.unwrap_or(1)),
            photometric.map_or("not given".into(), photometric_name),
        )));
    }
    let mut d = Decoder::new(Cursor::new(bytes)).map_err(|e| match (e, photometric) {
        (TiffError::UnsupportedError(TiffUnsupportedError::UnknownInterpretation), Some(p)) => {
            unsupported_photometric(p)
        }
        (e, _) => error(e),
    })?;

    let first = |v: Option<Vec<u16>>, default: u16| v.and_then(|v| v.first().copied()).unwrap_or(default);
    let sample_format = first(d.find_tag_unsigned_vec(Tag::SampleFormat).map_err(error)?, 1);
    let bits = first(d.find_tag_unsigned_vec(Tag::BitsPerSample).map_err(error)?, 1);
    match sample_format {
        1 => return Err(not_hdr(&format!("{} {bits}-bit integer TIFF image", article(bits)))),
        2 => return Err(not_hdr(&format!("{} {bits}-bit signed integer TIFF image", article(bits)))),
        3 if matches!(bits, 16 | 32 | 64) => {}
        3 => return Err(FileErrorKind::Unsupported(format!("TIFF: {bits}-bit floats (16, 32 and 64 bits are read)"))),
        f => return Err(FileErrorKind::Unsupported(format!("TIFF: sample format {f} (IEEE floats are read)"))),
    }
    let photometric = d.get_tag_unsigned::<u32>(Tag::PhotometricInterpretation).map_err(error)?;
    let base: &[&str] = match photometric {
        1 => &["Y"],
        2 => &["R", "G", "B"],
        p => return Err(unsupported_photometric(p)),
    };
    let samples = usize::from(d.find_tag_unsigned::<u16>(Tag::SamplesPerPixel).map_err(error)?.unwrap_or(1));
    let extra = d.find_tag_unsigned_vec::<u16>(Tag::ExtraSamples).map_err(error)?.unwrap_or_default();
    let mut channels: Vec<String> = base.iter().map(|c| c.to_string()).collect();
    // The extra samples are the last ones; ExtraSamples 1 and 2 are associated and unassociated alpha.
    channels.extend((base.len()..samples).map(|j| {
        let kind = (j + extra.len()).checked_sub(samples).and_then(|k| extra.get(k));
        if matches!(kind, Some(1 | 2)) { "A" } else { "extra" }.to_string()
    }));

    let (w, h) = d.dimensions().map_err(error)?;
    let (width, height) = (w as usize, h as usize);
    limits.check(width, height, samples)?;
    // Tiles are stored whole: they cover the image padded to whole tiles, and the decoder works on that area.
    let (cw, ch) = d.chunk_dimensions();
    let tiled = d.get_chunk_type() == ChunkType::Tile;
    let pad = |n: u32, tile: u32| u64::from(n.div_ceil(tile.max(1))) * u64::from(tile);
    let covered = if tiled { (pad(w, cw), pad(h, ch)) } else { (u64::from(w), u64::from(h)) };
    if tiled {
        let size = |n: u64| usize::try_from(n).unwrap_or(usize::MAX);
        limits.check(size(covered.0), size(covered.1), samples)?;
    }
    let raw = covered.0.saturating_mul(covered.1).saturating_mul(samples as u64 * u64::from(bits / 8));
    let stored = bytes.len() as u64;
    if raw > stored.saturating_mul(MAX_COMPRESSION_RATIO) {
        return Err(invalid(format!(
            "TIFF: a {w}x{h} image of {samples} {bits}-bit samples needs {raw} bytes, more than {stored} stored \
             bytes can hold"
        )));
    }

    let colour = d.colortype().map_err(error)?;
    let compression = d.get_tag_unsigned::<u16>(Tag::Compression).map_err(error)?;
    let predictor = d.find_tag_unsigned::<u16>(Tag::Predictor).map_err(error)?.and_then(Predictor::from_u16);
    let planar = d.find_tag_unsigned::<u16>(Tag::PlanarConfiguration).map_err(error)? == Some(2);
    // The number of samples per pixel the decoder gives: RGB, RGBA (the first extra sample alpha) or all of them.
    let n = usize::from(colour.num_samples());
    let predicted = match predictor {
        Some(Predictor::Horizontal) => " with horizontal predictor",
        Some(Predictor::FloatingPoint) => " with floating-point predictor",
        _ => "",
    };
    if !planar && n < samples && !predicted.is_empty() {
        // tiff 0.11 drops such samples from a chunky row before it undoes the predictor, which needs all of them.
        return Err(FileErrorKind::Unsupported(format!(
            "TIFF: {samples} interleaved samples per pixel{predicted}, of which {n} are read: the `tiff` crate \
             decodes this layout wrongly (such a file is read when planar, without a predictor, or with alpha as its \
             only extra sample)"
        )));
    }
    let name = if base.len() == 1 { "grey" } else { "RGB" };
    let layout = match (channels.len() - base.len(), channels.last().map(String::as_str)) {
        (0, _) => name.to_string(),
        (1, Some("A")) if base.len() == 3 => "RGBA".to_string(),
        (1, Some("A")) => format!("{name} + alpha"),
        (1, _) => format!("{name} + 1 extra sample"),
        (k, _) => format!("{name} + {k} extra samples"),
    };
    let compression = compression_name(u32::from(compression));
    let mut encoding = format!("{bits}-bit float {layout}, {compression}{predicted}");
    if tiled {
        encoding.push_str(&format!(", tiled {cw}x{ch}"));
    } else {
        let rows = ch.min(h);
        encoding.push_str(&format!(", strips of {rows} row{}", if rows == 1 { "" } else { "s" }));
    }
    if planar {
        encoding.push_str(", planar");
    }
    if bytes.starts_with(b"MM") {
        encoding.push_str(", big-endian");
    }
    if matches!(bytes.get(2..4), Some([43, 0] | [0, 43])) {
        encoding.push_str(", BigTIFF");
    }

    // The output buffer may hold the checked image and no more. Chunks are streamed from the file in memory, so
    // their stored size needs no limit of its own (the crate's default, 128 MiB, would refuse a large one-strip
    // file).
    let mut crate_limits = tiff::decoder::Limits::default();
    crate_limits.decoding_buffer_size = usize::try_from(raw).unwrap_or(usize::MAX);
    crate_limits.intermediate_buffer_size = usize::MAX;
    let mut d = d.with_limits(crate_limits);
    let mut result = DecodingResult::F32(Vec::new());
    d.read_image_to_buffer(&mut result).map_err(error)?;
    let values: Vec<f32> = match result {
        DecodingResult::F32(v) => v,
        DecodingResult::F16(v) => v.iter().map(|x| x.to_f32()).collect(),
        DecodingResult::F64(v) => v.iter().map(|&x| x as f32).collect(),
        _ => return Err(invalid("TIFF: the decoder gave integers for float samples")),
    };
    // Chunky: the decoded samples of a pixel side by side; planar: one plane per sample.
    let area = width * height;
    if n < base.len() || values.len() != area * n {
        return Err(invalid(format!("TIFF: decoded {} samples, expected {area}x{n}", values.len())));
    }
    let at = |i: usize, c: usize| if planar { values[c * area + i] } else { values[i * n + c] };
    let mut pixels = Vec::new();
    pixels.try_reserve_exact(area).map_err(|_| FileErrorKind::TooLarge(format!("cannot allocate {w}x{h}")))?;
    if base.len() == 1 {
        pixels.extend((0..area).map(|i| [at(i, 0); 3]));
    } else {
        pixels.extend((0..area).map(|i| [at(i, 0), at(i, 1), at(i, 2)]));
    }
    Ok(Tiff { width, height, pixels, channels, encoding, icc_profile: tags.iter().any(|e| e.0 == ICC_PROFILE) })
}

/// "a" or "an" before a number of bits as it is spoken ("an 8-bit", "a 16-bit").
fn article(bits: u16) -> &'static str {
    if matches!(bits, 8 | 11 | 18) {
        "an"
    } else {
        "a"
    }
}

/// The `tiff` crate's error as ours: what the file lacks or breaks is invalid, what the crate cannot decode is
/// unsupported.
/// The `tiff` crate's error as this crate's.
pub(crate) fn error(e: TiffError) -> FileErrorKind {
    match e {
        TiffError::UnsupportedError(u) => FileErrorKind::Unsupported(format!("TIFF: {u}")),
        TiffError::LimitsExceeded => FileErrorKind::TooLarge("TIFF: over the decoder's memory limit".into()),
        e => invalid(format!("TIFF: {e}")),
    }
}

fn unsupported_photometric(p: u32) -> FileErrorKind {
    FileErrorKind::Unsupported(format!(
        "TIFF: photometric interpretation {}: only RGB and grey (BlackIsZero) float TIFF are read",
        photometric_name(p)
    ))
}

/// A photometric interpretation's name and number, e.g. `CMYK (5)`.
fn photometric_name(p: u32) -> String {
    let name = match p {
        0 => "WhiteIsZero",
        1 => "BlackIsZero",
        2 => "RGB",
        3 => "palette",
        4 => "transparency mask",
        5 => "CMYK",
        6 => "YCbCr",
        8 => "CIE L*a*b*",
        9 => "ICC L*a*b*",
        10 => "ITU L*a*b*",
        32803 => "CFA",
        32844 => "LogL",
        32845 => "LogLuv",
        34892 => "LinearRaw",
        _ => return format!("{p}"),
    };
    format!("{name} ({p})")
}

/// A compression's name (`LZW`, `deflate`, ...), or its number.
fn compression_name(c: u32) -> String {
    let name = match u16::try_from(c).ok().map(CompressionMethod::from_u16_exhaustive) {
        Some(CompressionMethod::None) => "uncompressed",
        Some(CompressionMethod::LZW) => "LZW",
        Some(CompressionMethod::Deflate | CompressionMethod::OldDeflate) => "deflate",
        Some(CompressionMethod::PackBits) => "PackBits",
        Some(CompressionMethod::ZSTD) => "zstd",
        Some(CompressionMethod::ModernJPEG | CompressionMethod::JPEG) => "JPEG",
        _ if c == 34676 => "SGILOG",
        _ if c == 34677 => "SGILOG24",
        _ => return format!("compression {c}"),
    };
    name.to_string()
}

/// The tags of the file's first IFD, each with its value where that is one SHORT or LONG; `None` if the header or
/// the IFD's entry count cannot be read (the `tiff` crate then says what is wrong).
fn first_ifd(bytes: &[u8]) -> Option<Vec<(u16, Option<u32>)>> {
    let little = match bytes.get(..2)? {
        b"II" => true,
        b"MM" => false,
        _ => return None,
    };
    let field = |at: usize, n: usize| -> Option<u64> {
        let b = bytes.get(at..at.checked_add(n)?)?;
        let fold = |v: u64, x: &u8| v << 8 | u64::from(*x);
        Some(if little { b.iter().rev().fold(0, fold) } else { b.iter().fold(0, fold) })
    };
    let big = field(2, 2)? == 43;
    let (ifd, count, entry, head) = if big {
        let ifd = usize::try_from(field(8, 8)?).ok()?;
        (ifd, field(ifd, 8)?, 20, 8)
    } else {
        let ifd = usize::try_from(field(4, 4)?).ok()?;
        (ifd, field(ifd, 2)?, 12, 2)
    };
    let mut tags = Vec::new();
    for k in 0..count {
        // An entry: tag (2 bytes), type (2), count (4; BigTIFF 8), then the value or its offset (4; BigTIFF 8).
        let Some(at) = usize::try_from(k).ok().and_then(|k| k.checked_mul(entry)?.checked_add(ifd + head)) else {
            break;
        };
        let (Some(tag), Some(ty), Some(n)) = (field(at, 2), field(at + 2, 2), field(at + 4, if big { 8 } else { 4 }))
        else {
            break;
        };
        let value_at = at + if big { 12 } else { 8 };
        let value = match (ty, n) {
            (3, 1) => field(value_at, 2),
            (4, 1) => field(value_at, 4),
            _ => None,
        };
        tags.push((tag as u16, value.map(|v| v as u32)));
    }
    Some(tags)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_data;
    use tiff::encoder::{colortype, Compression, DeflateLevel, TiffEncoder};
    use tiff::tags::ExtraSamples;

    /// Samples a float TIFF may hold: a ramp over many decades, and in front of it the awkward values.
    fn awkward(n: usize) -> Vec<f32> {
        let special = [
            -0.25,
            f32::MAX,
            f32::from_bits(1), // the smallest subnormal
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -1e-30,
            1e30,
            3.0,
        ];
        (0..n).map(|i| special.get(i).copied().unwrap_or(10f32.powf(i as f32 * 0.37 - 9.0))).collect()
    }

    fn bits(pixels: &[[f32; 3]]) -> Vec<u32> {
        pixels.iter().flatten().map(|v| v.to_bits()).collect()
    }

    fn rgb_bits(samples: &[f32], per_pixel: usize) -> Vec<u32> {
        samples.chunks(per_pixel).flat_map(|p| &p[..3]).map(|v| v.to_bits()).collect()
    }

    /// A TIFF of `C` samples written by the `tiff` crate's encoder.
    fn encoded<C: colortype::ColorType>(w: u32, h: u32, data: &[C::Inner], compression: Compression) -> Vec<u8>
    where
        [C::Inner]: tiff::encoder::TiffValue,
    {
        let mut out = Cursor::new(Vec::new());
        TiffEncoder::new(&mut out).unwrap().with_compression(compression).write_image::<C>(w, h, data).unwrap();
        out.into_inner()
    }

    /// A grey 32-bit float TIFF written tag by tag: `data` as its one chunk, then the tags of a w x h image in one
    /// strip (one tile where `tags` give a `TileWidth`), then `tags`, which replace those of the same name (each
    /// value a SHORT where it fits, else a LONG).
    fn crafted(w: u32, h: u32, data: &[f32], tags: &[(Tag, u32)]) -> Vec<u8> {
        let mut out = Cursor::new(Vec::new());
        let mut tiff = TiffEncoder::new(&mut out).unwrap();
        let mut dir = tiff.image_directory().unwrap();
        let offset = u32::try_from(dir.write_data(data).unwrap()).unwrap();
        let length = u32::try_from(data.len() * 4).unwrap();
        let defaults = [
            (Tag::ImageWidth, w),
            (Tag::ImageLength, h),
            (Tag::BitsPerSample, 32),
            (Tag::SampleFormat, 3),
            (Tag::SamplesPerPixel, 1),
            (Tag::PhotometricInterpretation, 1),
            (Tag::Compression, 1),
        ];
        let chunk = if tags.iter().any(|t| t.0 == Tag::TileWidth) {
            [(Tag::TileOffsets, offset), (Tag::TileByteCounts, length), (Tag::TileLength, h)]
        } else {
            [(Tag::StripOffsets, offset), (Tag::StripByteCounts, length), (Tag::RowsPerStrip, h)]
        };
        for &(tag, value) in defaults.iter().chain(&chunk).chain(tags) {
            match u16::try_from(value) {
                Ok(short) => dir.write_tag(tag, short).unwrap(),
                Err(_) => dir.write_tag(tag, value).unwrap(),
            }
        }
        dir.finish().unwrap();
        out.into_inner()
    }

    #[test]
    fn float32_rgb_decodes_bit_for_bit_in_every_compression_the_encoder_writes() {
        let (w, h) = (7, 5);
        let data = awkward(w * h * 3);
        let deflate = Compression::Deflate(DeflateLevel::Best);
        for compression in [Compression::Uncompressed, Compression::Lzw, deflate, Compression::Packbits] {
            let file = encoded::<colortype::RGB32Float>(w as u32, h as u32, &data, compression);
            let t = decode(&file, &Limits::default()).unwrap();
            assert_eq!((t.width, t.height, t.channels.join(",")), (w, h, "R,G,B".to_string()));
            assert_eq!(bits(&t.pixels), rgb_bits(&data, 3), "{}", t.encoding);
            assert!(t.encoding.starts_with("32-bit float RGB, "), "{}", t.encoding);
        }
    }

    #[test]
    fn alpha_and_other_extra_samples_are_left_out() {
        let (w, h) = (6, 4);
        let data = awkward(w * h * 4);
        for (extra, channel, layout) in [
            (ExtraSamples::UnassociatedAlpha, "A", "RGBA, LZW"),
            (ExtraSamples::Unspecified, "extra", "RGB + 1 extra sample, LZW"),
        ] {
            let mut out = Cursor::new(Vec::new());
            let mut tiff = TiffEncoder::new(&mut out).unwrap().with_compression(Compression::Lzw);
            let mut image = tiff.new_image::<colortype::RGBA32Float>(w as u32, h as u32).unwrap();
            image.encoder().write_tag(Tag::ExtraSamples, &[extra.to_u16()][..]).unwrap();
            image.write_data(&data).unwrap();
            let t = decode(out.get_ref(), &Limits::default()).unwrap();
            assert_eq!(t.channels, ["R", "G", "B", channel]);
            assert!(t.encoding.starts_with(&format!("32-bit float {layout}")), "{}", t.encoding);
            assert_eq!(bits(&t.pixels), rgb_bits(&data, 4), "{layout}");
        }
    }

    #[test]
    fn interleaved_extra_samples_under_a_predictor_are_refused() {
        // The crate would drop the fourth sample of each pixel before undoing the predictor, and give wrong values.
        let rgbx = [(Tag::PhotometricInterpretation, 2), (Tag::SamplesPerPixel, 4), (Tag::ExtraSamples, 0)];
        for predictor in [2, 3] {
            let file = crafted(1, 1, &[1.0; 4], &[rgbx.as_slice(), &[(Tag::Predictor, predictor)]].concat());
            match decode(&file, &Limits::default()) {
                Err(FileErrorKind::Unsupported(m)) => {
                    assert!(m.contains("4 interleaved samples per pixel with"), "{m}")
                }
                other => panic!("predictor {predictor}: {other:?}"),
            }
        }
    }

    #[test]
    fn grey_is_replicated_to_rgb() {
        let (w, h) = (5, 3);
        let data = awkward(w * h);
        let file = encoded::<colortype::Gray32Float>(w as u32, h as u32, &data, Compression::Lzw);
        let t = decode(&file, &Limits::default()).unwrap();
        assert_eq!(t.channels, ["Y"]);
        assert!(t.encoding.starts_with("32-bit float grey, LZW"), "{}", t.encoding);
        let grey: Vec<u32> = data.iter().flat_map(|v| [v.to_bits(); 3]).collect();
        assert_eq!(bits(&t.pixels), grey);
    }

    #[test]
    fn float64_is_rounded_to_the_nearest_f32() {
        // Between two f32 neighbours, past the f32 range, and below its subnormals.
        let data = [1.0 + 2f64.powi(-24) * 1.5, 1e300, -1e300, 1e-50, 0.1, -0.1];
        let file = encoded::<colortype::RGB64Float>(2, 1, &data, Compression::Uncompressed);
        let t = decode(&file, &Limits::default()).unwrap();
        let expected = [1.0 + 2f32.powi(-23), f32::INFINITY, f32::NEG_INFINITY, 0.0, 0.1, -0.1];
        assert_eq!(bits(&t.pixels), expected.map(f32::to_bits));
        assert!(t.encoding.starts_with("64-bit float RGB, uncompressed"), "{}", t.encoding);
    }

    #[test]
    fn integer_samples_are_display_values() {
        let rgb8 = encoded::<colortype::RGB8>(2, 2, &[7; 12], Compression::Uncompressed);
        let grey16 = encoded::<colortype::Gray16>(2, 2, &[7; 4], Compression::Lzw);
        let signed = encoded::<colortype::GrayI16>(2, 2, &[-7; 4], Compression::Uncompressed);
        for (file, what) in [
            (rgb8, "an 8-bit integer TIFF image"),
            (grey16, "a 16-bit integer TIFF image"),
            (signed, "a 16-bit signed integer TIFF image"),
        ] {
            match decode(&file, &Limits::default()) {
                Err(FileErrorKind::NotHdr(m)) => {
                    assert!(m.starts_with(&format!("{what}, which holds display values")), "{m}");
                    assert!(m.contains("float TIFF"), "{m}");
                }
                other => panic!("{what}: {other:?}"),
            }
        }
    }

    #[test]
    fn logluv_is_refused_by_its_tags_before_decoding() {
        // Integer samples, as LogLuv files have them, and chunks that decode to nothing: the tags decide.
        for tags in [
            [(Tag::PhotometricInterpretation, 32845), (Tag::Compression, 34676), (Tag::SampleFormat, 2)],
            [(Tag::PhotometricInterpretation, 32844), (Tag::Compression, 34677), (Tag::BitsPerSample, 16)],
            [(Tag::PhotometricInterpretation, 2), (Tag::Compression, 34676), (Tag::SampleFormat, 1)],
        ] {
            match decode(&crafted(3, 2, &[0.0; 2], &tags), &Limits::default()) {
                Err(FileErrorKind::Unsupported(m)) => {
                    assert!(m.contains("SGI LogLuv") && m.contains("oiiotool") && m.contains("pfsout"), "{m}")
                }
                other => panic!("{tags:?}: {other:?}"),
            }
        }
        let real = std::fs::read(test_data::corpus().join("tiff/libtiff_logluv-3c-16b.tiff")).unwrap();
        match decode(&real, &Limits::default()) {
            Err(FileErrorKind::Unsupported(m)) => {
                assert!(m.contains("compression SGILOG, photometric LogLuv (32845)"), "{m}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn other_photometric_interpretations_are_named() {
        for (photometric, name) in [(0, "WhiteIsZero (0)"), (3, "palette (3)"), (5, "CMYK (5)"), (32803, "CFA")] {
            let file = crafted(2, 2, &[1.0; 4], &[(Tag::PhotometricInterpretation, photometric)]);
            match decode(&file, &Limits::default()) {
                Err(FileErrorKind::Unsupported(m)) => {
                    assert!(m.contains(&format!("photometric interpretation {name}")), "{m}")
                }
                other => panic!("{name}: {other:?}"),
            }
        }
        let ycbcr = crafted(1, 1, &[1.0; 3], &[(Tag::PhotometricInterpretation, 6), (Tag::SamplesPerPixel, 3)]);
        assert!(
            matches!(decode(&ycbcr, &Limits::default()), Err(FileErrorKind::Unsupported(m)) if m.contains("YCbCr"))
        );
    }

    #[test]
    fn sizes_are_checked_against_the_limits_and_the_file_before_decoding() {
        let limits = Limits::default();
        let claim = |n: u32| [(Tag::ImageWidth, n), (Tag::ImageLength, n), (Tag::RowsPerStrip, n)];
        let huge = crafted(2, 2, &[1.0; 4], &claim(100_000));
        assert!(matches!(decode(&huge, &limits), Err(FileErrorKind::TooLarge(_))));
        let small = Limits { max_samples: 15 };
        assert!(matches!(decode(&crafted(4, 4, &[1.0; 16], &[]), &small), Err(FileErrorKind::TooLarge(_))));
        assert!(decode(&crafted(4, 4, &[1.0; 16], &[]), &Limits { max_samples: 16 }).is_ok());
        // Within the limits but not within what 16 stored samples can decode to.
        let lying = crafted(2, 2, &[1.0; 4], &claim(2000));
        match decode(&lying, &limits) {
            Err(FileErrorKind::Invalid(m)) => assert!(m.contains("stored bytes can hold"), "{m}"),
            other => panic!("{other:?}"),
        }
        // A one-pixel image in tiles far larger than it: the tiles' area is what the decoder works on.
        let tiled = |size: u32| crafted(1, 1, &[1.0; 16], &[(Tag::TileWidth, size), (Tag::TileLength, size)]);
        assert!(matches!(decode(&tiled(1 << 16), &limits), Err(FileErrorKind::TooLarge(_))));
        match decode(&tiled(1 << 12), &limits) {
            Err(FileErrorKind::Invalid(m)) => assert!(m.contains("stored bytes can hold"), "{m}"),
            other => panic!("{other:?}"),
        }
        let t = decode(&tiled(16), &limits).unwrap();
        assert_eq!((t.width, t.height, t.pixels[0], t.encoding.contains("tiled 16x16")), (1, 1, [1.0; 3], true));
    }

    #[test]
    fn every_truncation_of_a_file_is_an_error_not_a_panic() {
        // Called directly: `read` would turn a panic into an error.
        let data = awkward(4 * 3 * 3);
        let deflate = encoded::<colortype::RGB32Float>(4, 3, &data, Compression::Deflate(DeflateLevel::Fast));
        let lzw = encoded::<colortype::Gray32Float>(4, 3, &data[..12], Compression::Lzw);
        for file in [deflate, lzw] {
            assert!(decode(&file, &Limits::default()).is_ok());
            for n in 0..file.len() {
                match decode(&file[..n], &Limits::default()) {
                    Err(FileErrorKind::Invalid(m)) => assert!(m.starts_with("TIFF: "), "{n}: {m}"),
                    other => panic!("{n} of {} bytes: {other:?}", file.len()),
                }
            }
        }
    }

    fn read_bytes(file: &[u8]) -> crate::HdrImage {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("image.tif");
        std::fs::write(&path, file).unwrap();
        crate::read(&path, &Default::default()).unwrap()
    }

    #[test]
    fn read_keeps_finite_non_negative_samples_bit_for_bit() {
        // Without primaries the file's RGB is the working space's: nothing is converted, nothing repaired.
        let data: Vec<f32> =
            awkward(9 * 4 * 3).into_iter().map(|v| if v.is_finite() { v.abs() } else { 2.5 }).collect();
        let image = read_bytes(&encoded::<colortype::RGB32Float>(9, 4, &data, Compression::Lzw));
        assert!(image.info.sanitized.is_clean(), "{:?}", image.info.sanitized);
        assert_eq!(bits(image.frame.pixels()), rgb_bits(&data, 3));
        assert_eq!(image.info.format, "TIFF (32-bit float RGB, LZW, strips of 4 rows)");
        assert_eq!(image.info.primaries_source, "Rec. 709 / sRGB (default: the file names none)");
        assert_eq!(image.info.calibration, Default::default());
    }

    #[test]
    fn an_icc_profile_is_noted_as_not_read() {
        let mut out = Cursor::new(Vec::new());
        let mut tiff = TiffEncoder::new(&mut out).unwrap();
        let mut image = tiff.new_image::<colortype::Gray32Float>(2, 1).unwrap();
        image.encoder().write_tag(Tag::IccProfile, &[0u8; 132][..]).unwrap();
        image.write_data(&[1.0, 2.0]).unwrap();
        let source = read_bytes(out.get_ref()).info.primaries_source;
        assert_eq!(source, "Rec. 709 / sRGB (default: the file's ICC profile is not read)");
    }

    #[test]
    fn classic_and_big_tiff_are_read_in_both_byte_orders() {
        let data = [0.5f32, 1.5, 2.5, 4.0, 8.0, 16.0];
        let mut big = Cursor::new(Vec::new());
        TiffEncoder::new_big(&mut big).unwrap().write_image::<colortype::RGB32Float>(2, 1, &data).unwrap();
        let little = encoded::<colortype::RGB32Float>(2, 1, &data, Compression::Uncompressed);
        for (file, magic, format) in [(little, b"II*\0", "strips of 1 row)"), (big.into_inner(), b"II+\0", "BigTIFF)")]
        {
            assert!(file.starts_with(magic));
            let image = read_bytes(&file);
            assert_eq!(bits(image.frame.pixels()), data.map(f32::to_bits));
            assert!(image.info.format.ends_with(format), "{}", image.info.format);
        }
        for (name, magic) in [("rgb_f32_big_endian.tif", b"MM\0*"), ("rgba_f32_bigtiff_big_endian.tif", b"MM\0+")] {
            let file = std::fs::read(test_data::corpus().join("tiff").join(name)).unwrap();
            assert!(file.starts_with(magic), "{name}");
            assert!(read_bytes(&file).info.format.contains("big-endian"), "{name}");
        }
    }

    /// The corpus's float TIFFs, what their encoding must say, and the PFM holding the samples they must decode to.
    const FIXTURES: [(&str, &[&str], &str); 7] = [
        (
            "rgb_f32_tiled_deflate_fp_predictor.tif",
            &["RGB, deflate with floating-point predictor, tiled 16x16"],
            "rgb_f32.pfm",
        ),
        ("rgb_f16_strips_lzw.tif", &["16-bit float RGB, LZW, strips of 4 rows"], "rgb_f16.pfm"),
        ("rgb_f32_planar.tif", &["32-bit float RGB, uncompressed, strips of 5 rows, planar"], "rgb_f32.pfm"),
        ("rgb_f32_big_endian.tif", &["32-bit float RGB, LZW, strips of 16 rows, big-endian"], "rgb_f32.pfm"),
        ("rgba_f32_bigtiff_big_endian.tif", &["RGBA, deflate", "big-endian, BigTIFF"], "rgb_f32.pfm"),
        (
            "libtiff_test_float64_predictor2_le_lzw.tif",
            &["64-bit float grey, LZW with horizontal predictor"],
            "libtiff_float64_predictor2.pfm",
        ),
        (
            "libtiff_test_float64_predictor2_be_lzw.tif",
            &["64-bit float grey", "big-endian"],
            "libtiff_float64_predictor2.pfm",
        ),
    ];

    #[test]
    fn independent_writers_files_decode_to_the_samples_they_stored() {
        let dir = test_data::corpus().join("tiff");
        for (name, encoding, expected) in FIXTURES {
            let t = decode(&std::fs::read(dir.join(name)).unwrap(), &Limits::default()).unwrap();
            let pfm = crate::pfm::decode(&std::fs::read(dir.join(expected)).unwrap(), &Limits::default()).unwrap();
            assert_eq!((t.width, t.height), (pfm.width, pfm.height), "{name}");
            assert_eq!(bits(&t.pixels), bits(&pfm.pixels), "{name}");
            for e in encoding {
                assert!(t.encoding.contains(e), "{name}: {}", t.encoding);
            }
        }
        let grey = decode(&std::fs::read(dir.join("grey_u8.tif")).unwrap(), &Limits::default());
        assert!(matches!(grey, Err(FileErrorKind::NotHdr(m)) if m.starts_with("an 8-bit integer TIFF image")));
    }
}
