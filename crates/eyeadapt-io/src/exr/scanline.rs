//! Our own reader for scan-line parts with subsampled channels (luminance/chroma files), which the `exr` crate
//! refuses while validating headers ("channel subsampling not supported yet", `meta/attribute.rs`).
//!
//! It reuses what the crate offers without that validation: the header parser (`MetaData::read_from_file`) and the
//! decompressors (`Compression::decompress_image_section_from_le`), told the block's real byte size (their size
//! check multiplies the block's pixels by the unsubsampled bytes per pixel: "FIXME this needs to account for
//! subsampling", `compression/mod.rs`). B44 goes through [`super::b44`] instead, whose subsampled case the crate gets
//! wrong. What it does itself, after OpenEXR's file layout (openexr.com, "OpenEXR File Layout"): find the offset
//! table after the headers, read each chunk (part number in multi-part files, first line, byte count, data), and
//! split a decompressed block into channels: for each line of the block, for each channel in name order that has
//! samples on that line (`y % y_sampling == 0`), that channel's `width / x_sampling` samples.
//!
//! Bounds: the offset table and every chunk must lie in the file; a chunk may not be larger than a raw block; the
//! pixels the header declares may not exceed the bytes stored times [`MAX_COMPRESSION_RATIO`]; all of it is checked
//! before the pixel buffers are allocated (the caller has checked the data window against the [`crate::Limits`]).

use super::b44;
use super::block::ChannelLayout;
use crate::error::{invalid, FileErrorKind};
use exr::compression::Compression;
use exr::meta::attribute::{IntegerBounds, SampleType};
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use half::f16;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

/// Far above the best ratio of raw to stored bytes of any OpenEXR codec (deflate's is about 1032:1, B44's 32:3): a
/// file whose chunks hold fewer bytes than its pixels divided by this is refused before anything is allocated.
pub(super) const MAX_COMPRESSION_RATIO: u64 = 4096;

/// One channel's samples at its own resolution, row-major, top row first.
#[derive(Debug)]
pub(super) struct Samples {
    /// Samples per line.
    pub width: usize,
    /// Lines.
    pub height: usize,
    /// The samples (UINT converted by value).
    pub values: Vec<f32>,
}

/// Whether any channel of this part is subsampled.
pub(super) fn is_subsampled(header: &Header) -> bool {
    header.channels.list.iter().any(|c| c.sampling.x() != 1 || c.sampling.y() != 1)
}

fn io_error(e: std::io::Error) -> FileErrorKind {
    if e.kind() == std::io::ErrorKind::UnexpectedEof {
        invalid("OpenEXR: the file ends inside its headers or chunks")
    } else {
        FileErrorKind::Io(e)
    }
}

fn read_array<const N: usize>(r: &mut impl Read) -> Result<[u8; N], FileErrorKind> {
    let mut b = [0u8; N];
    r.read_exact(&mut b).map_err(io_error)?;
    Ok(b)
}

/// Skip a NUL-terminated attribute name or type name (at most 255 bytes); returns its length.
fn skip_name(r: &mut impl Read) -> Result<usize, FileErrorKind> {
    for n in 0..256 {
        if read_array::<1>(r)?[0] == 0 {
            return Ok(n);
        }
    }
    Err(invalid("OpenEXR: attribute name longer than 255 bytes"))
}

/// Where the offset tables start: after the magic number and version field (8 bytes) and the headers, each a list
/// of attributes (`name\0 type\0 i32 size, value`) ended by an empty name; a multi-part file ends its headers with
/// one more empty name.
fn offset_tables_start(f: &mut BufReader<File>, len: u64, multipart: bool) -> Result<u64, FileErrorKind> {
    f.seek(SeekFrom::Start(8))?;
    loop {
        while skip_name(f)? > 0 {
            skip_name(f)?;
            let size = u64::try_from(i32::from_le_bytes(read_array(f)?))
                .map_err(|_| invalid("OpenEXR: negative attribute size"))?;
            if f.stream_position()? + size > len {
                return Err(invalid("OpenEXR: attribute past the end of the file"));
            }
            f.seek_relative(size as i64)?;
        }
        if !multipart || read_array::<1>(f)?[0] == 0 {
            return Ok(f.stream_position()?);
        }
        f.seek_relative(-1)?;
    }
}

/// Check that every channel's sampling divides the data window (OpenEXR requires it: `ImfHeader.cpp`,
/// `sanityCheck`), so that relative and absolute line parities agree and every line has `width / x_sampling`
/// samples.
fn check_sampling(header: &Header) -> Result<(), FileErrorKind> {
    let origin = header.own_attributes.layer_position;
    let size = header.layer_size;
    for c in &header.channels.list {
        let (sx, sy) = (c.sampling.x() as i64, c.sampling.y() as i64);
        let divides = |position: i32, extent: usize, s: i64| {
            s > 0 && i64::from(position).rem_euclid(s) == 0 && (extent as i64) % s == 0
        };
        if !divides(origin.x(), size.width(), sx) || !divides(origin.y(), size.height(), sy) {
            return Err(invalid(format!(
                "OpenEXR: channel {} sampled {sx}x{sy} does not divide the data window ({}, {}) {}x{}",
                c.name,
                origin.x(),
                origin.y(),
                size.width(),
                size.height()
            )));
        }
    }
    Ok(())
}

/// The channels' layouts in the block of `lines` lines starting `y0` lines below the top of the data window.
fn layout(header: &Header, y0: usize, lines: usize) -> Vec<ChannelLayout> {
    header
        .channels
        .list
        .iter()
        .map(|c| {
            let sy = c.sampling.y();
            ChannelLayout {
                width: header.layer_size.width() / c.sampling.x(),
                height: (y0 + lines).div_ceil(sy) - y0.div_ceil(sy),
                y_sampling: sy,
                half: c.sample_type == SampleType::F16,
                uint: c.sample_type == SampleType::U32,
                linear: c.quantize_linearly,
            }
        })
        .collect()
}

/// Split a block in OpenEXR's line-interleaved layout into channels; `little` when the bytes are as stored, else
/// in this machine's order (what the `exr` crate's decompressors return).
fn split_lines(
    bytes: &[u8],
    layout: &[ChannelLayout],
    y0: usize,
    lines: usize,
    little: bool,
) -> Result<Vec<Vec<f32>>, FileErrorKind> {
    let mut out: Vec<Vec<f32>> = layout.iter().map(|c| Vec::with_capacity(c.width * c.height)).collect();
    let mut rest = bytes;
    for y in y0..y0 + lines {
        for (c, o) in layout.iter().zip(out.iter_mut()) {
            if y % c.y_sampling != 0 {
                continue;
            }
            let (line, tail) =
                rest.split_at_checked(c.width * c.sample_bytes()).ok_or_else(|| invalid("OpenEXR: short block"))?;
            rest = tail;
            if c.half {
                o.extend(line.chunks_exact(2).map(|b| {
                    let bits = if little { u16::from_le_bytes([b[0], b[1]]) } else { u16::from_ne_bytes([b[0], b[1]]) };
                    f16::from_bits(bits).to_f32()
                }));
            } else {
                o.extend(line.chunks_exact(4).map(|b| {
                    let b = [b[0], b[1], b[2], b[3]];
                    c.value(if little { b } else { u32::from_ne_bytes(b).to_le_bytes() })
                }));
            }
        }
    }
    Ok(out)
}

/// Decompress one block into its channels.
fn decode_block(
    scratch: &mut Header,
    data: Vec<u8>,
    y0: usize,
    lines: usize,
    layout: &[ChannelLayout],
) -> Result<Vec<Vec<f32>>, FileErrorKind> {
    let raw: usize = layout.iter().map(ChannelLayout::bytes).sum();
    if data.len() == raw {
        // Stored raw: no compression, or compression that did not make the block smaller.
        return split_lines(&data, layout, y0, lines, true);
    }
    let compression = scratch.compression;
    match compression {
        Compression::Uncompressed => Err(invalid("OpenEXR: uncompressed block of the wrong size")),
        Compression::B44 | Compression::B44A => b44::decode(&data, layout),
        Compression::PIZ if layout.iter().any(|c| !lines.is_multiple_of(c.y_sampling)) => {
            Err(FileErrorKind::Unsupported(
                "OpenEXR PIZ blocks whose line count the channels' y sampling does not divide".into(),
            ))
        }
        _ => {
            let width = scratch.layer_size.width();
            let area = width * lines;
            if !raw.is_multiple_of(area) {
                return Err(FileErrorKind::Unsupported(format!("OpenEXR {compression} with this channel subsampling")));
            }
            // The decompressors expect `pixels × bytes_per_pixel` bytes; this makes that the block's real size.
            scratch.channels.bytes_per_pixel = raw / area;
            let y = i32::try_from(y0).map_err(|_| invalid("OpenEXR: data window too tall"))?;
            let bounds = IntegerBounds::new((0, y), (width, lines));
            let bytes =
                compression.decompress_image_section_from_le(scratch, data, bounds, false).map_err(super::exr_error)?;
            if bytes.len() != raw {
                return Err(invalid(format!("OpenEXR: {compression} block decompressed to the wrong size")));
            }
            split_lines(&bytes, layout, y0, lines, false)
        }
    }
}

/// Read the channels `wanted` (indices into the part's channel list) of scan-line part `part`, each at its own
/// resolution.
pub(super) fn read(path: &Path, meta: &MetaData, part: usize, wanted: &[usize]) -> Result<Vec<Samples>, FileErrorKind> {
    let header = meta.headers.get(part).ok_or_else(|| invalid("OpenEXR: no such part"))?;
    if header.deep {
        return Err(FileErrorKind::Unsupported("deep data".into()));
    }
    if header.blocks != BlockDescription::ScanLines {
        return Err(FileErrorKind::Unsupported("OpenEXR subsampled channels in a tiled part".into()));
    }
    check_sampling(header)?;
    let height = header.layer_size.height();
    let lines_per_block = header.compression.scan_lines_per_block();
    let blocks = height.div_ceil(lines_per_block);
    if header.chunk_count != blocks {
        return Err(invalid("OpenEXR: chunk count does not match the data window"));
    }

    let mut f = BufReader::new(File::open(path)?);
    let len = f.get_ref().metadata()?.len();
    let multipart = meta.requirements.is_multilayer();
    let tables = offset_tables_start(&mut f, len, multipart)?;
    let before: u64 = meta.headers[..part].iter().map(|h| h.chunk_count as u64 * 8).sum();
    let table = tables + before;
    let table_end = table + blocks as u64 * 8;
    if table_end > len {
        return Err(invalid("OpenEXR: offset table past the end of the file"));
    }
    f.seek(SeekFrom::Start(table))?;
    let offsets: Vec<u64> =
        (0..blocks).map(|_| read_array(&mut f).map(u64::from_le_bytes)).collect::<Result<_, _>>()?;

    // Where each block's data is, checked against the file before anything large is allocated.
    let prefix = if multipart { 4 } else { 0 };
    let max_block = header.max_block_byte_size() as u64;
    let mut chunks: Vec<Option<(u64, usize)>> = vec![None; blocks];
    let mut stored = 0u64;
    for &offset in &offsets {
        if offset < table_end || offset.saturating_add(prefix + 8) > len {
            return Err(invalid(format!("OpenEXR: chunk offset {offset} outside the file")));
        }
        f.seek(SeekFrom::Start(offset))?;
        if multipart && i32::from_le_bytes(read_array(&mut f)?) as i64 != part as i64 {
            return Err(invalid("OpenEXR: chunk of another part in this part's offset table"));
        }
        let y = i32::from_le_bytes(read_array(&mut f)?);
        let size = i32::from_le_bytes(read_array(&mut f)?);
        let size = u64::try_from(size).map_err(|_| invalid("OpenEXR: negative chunk size"))?;
        let data = offset + prefix + 8;
        if size > max_block || data + size > len {
            return Err(invalid(format!("OpenEXR: chunk at {offset} of {size} bytes is too large or past the end")));
        }
        let rel = i64::from(y) - i64::from(header.own_attributes.layer_position.y());
        let k = rel / lines_per_block as i64;
        if rel < 0 || rel % lines_per_block as i64 != 0 || k >= blocks as i64 || chunks[k as usize].is_some() {
            return Err(invalid(format!("OpenEXR: chunk for line {y} is not a block start or comes twice")));
        }
        chunks[k as usize] = Some((data, size as usize));
        stored += size + 8;
    }
    let raw: u64 = layout(header, 0, height).iter().map(|c| c.bytes() as u64).sum();
    if raw > stored.saturating_mul(MAX_COMPRESSION_RATIO) {
        return Err(invalid(format!(
            "OpenEXR: {stored} bytes of chunks cannot hold the {raw} bytes of pixels the header declares"
        )));
    }

    let full = layout(header, 0, height);
    let mut out: Vec<Samples> = Vec::with_capacity(wanted.len());
    for &i in wanted {
        let c = full.get(i).ok_or_else(|| invalid("OpenEXR: no such channel"))?;
        out.push(Samples { width: c.width, height: c.height, values: Vec::with_capacity(c.width * c.height) });
    }
    let mut scratch = header.clone();
    for (k, chunk) in chunks.into_iter().enumerate() {
        let (at, size) = chunk.ok_or_else(|| invalid("OpenEXR: missing chunk"))?;
        let y0 = k * lines_per_block;
        let lines = lines_per_block.min(height - y0);
        let mut data = vec![0u8; size];
        f.seek(SeekFrom::Start(at))?;
        f.read_exact(&mut data).map_err(io_error)?;
        let block_layout = layout(header, y0, lines);
        let channels = decode_block(&mut scratch, data, y0, lines, &block_layout)?;
        for (o, &i) in out.iter_mut().zip(wanted) {
            o.values.extend_from_slice(&channels[i]);
        }
    }
    if out.iter().any(|o| o.values.len() != o.width * o.height) {
        return Err(invalid("OpenEXR: channel sample count does not match the data window"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_data::{data, files};

    fn read_all(path: &Path) -> Result<Vec<Samples>, FileErrorKind> {
        let meta = MetaData::read_from_file(path, false).map_err(super::super::exr_error)?;
        let wanted: Vec<usize> = (0..meta.headers[0].channels.list.len()).collect();
        read(path, &meta, 0, &wanted)
    }

    #[test]
    fn matches_the_exr_crate_bit_for_bit_on_every_compression() {
        // Full-resolution files, which both readers decode: the same chunks through our offset walk, block layout
        // and B44 decoder, and through the crate's reader.
        let corpus = [
            "edge/exr_openexr_tests/v1.7.test.planar.exr", // NONE, a FLOAT channel, an offset data window
            "edge/exr_displaywindow/imagers_cropping_datawindow_differs.exr", // RLE, FLOAT
            "stills/exr_codecs/office_comp_zips.exr",
            "stills/exr_codecs/tahoe128_zip.exr",
            "stills/exr_codecs/office_comp_dwab_piz.exr",
            "stills/exr_codecs/tahoe128_dwaa.exr",
            "stills/exr_codecs/office_comp_dwab_v2.exr",
            "stills/exr_codecs/tahoe128_b44.exr",
            "stills/exr_codecs/tahoe128_b44a.exr",
            "stills/exr_codecs/tahoe128_pxr24.exr",
        ];
        let full_only = ["none", "rle", "zips", "zip", "piz", "dwaa_v1", "dwab_v1"]
            .map(|c| format!("stills/exr_codecs/office_comp_{c}.exr"));
        let full_only: Vec<&str> = full_only.iter().map(String::as_str).collect();
        for (f, path) in files(&corpus, &full_only) {
            let ours = read_all(&path).unwrap_or_else(|e| panic!("{f}: {e}"));
            use exr::prelude::*;
            let image = read()
                .no_deep_data()
                .largest_resolution_level()
                .all_channels()
                .first_valid_layer()
                .all_attributes()
                .from_file(&path)
                .unwrap();
            let theirs = &image.layer_data.channel_data.list;
            assert_eq!(ours.len(), theirs.len(), "{f}");
            for (o, t) in ours.iter().zip(theirs) {
                let t: Vec<f32> = t.sample_data.values_as_f32().collect();
                assert!(o.values.iter().map(|v| v.to_bits()).eq(t.iter().map(|v| v.to_bits())), "{f}: {}", t.len());
            }
        }
    }

    #[test]
    fn damaged_luminance_chroma_files_give_errors_not_panics() {
        // A cut file is an error, through this reader and through `read`, whose message names the file. A flipped
        // bit in pixel data may decode to other pixels, of the original's channels and sizes; in headers, offset
        // tables and code tables it is an error.
        let dir = tempfile::tempdir().unwrap();
        let corpus = ["edge/exr_layout/Rec709_YC.exr", "stills/exr_codecs/tahoe128_b44.exr"];
        for (name, good_path) in files(&corpus, &["stills/exr_codecs/office_comp_b44.exr"]) {
            let good = std::fs::read(good_path).unwrap();
            let shape = |s: &[Samples]| s.iter().map(|c| (c.width, c.height)).collect::<Vec<_>>();
            let good_shape = shape(&read_all(&data(&name)).unwrap());
            let path = dir.path().join("damaged.exr");
            let mut seed = 0x2545_f491_4f6c_dd1du64;
            let mut next = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                seed
            };
            let (mut flips, mut refused) = (0, 0);
            for k in 0..48 {
                let mut bytes = good.clone();
                if k < 16 {
                    bytes.truncate(next() as usize % good.len()); // cut anywhere
                } else {
                    for _ in 0..1 + k % 4 {
                        let i = next() as usize % bytes.len();
                        bytes[i] ^= 1 << (next() % 8); // flip bits in headers, tables or data
                    }
                }
                std::fs::write(&path, &bytes).unwrap();
                let ours = read_all(&path);
                if k < 16 {
                    assert!(ours.is_err(), "{name} cut to {} bytes: read", bytes.len());
                    let e = crate::read(&path, &Default::default()).expect_err("a cut file");
                    assert!(e.to_string().contains("damaged.exr"), "{name} cut to {} bytes: {e}", bytes.len());
                    continue;
                }
                flips += 1;
                match ours {
                    Ok(s) => assert_eq!(shape(&s), good_shape, "{name}, flip {k}: decoded to other channels"),
                    Err(_) => refused += 1,
                }
            }
            // Measured: Rec709_YC (PIZ) 17 of 32 refused, the B44 files 0-1 (B44 stores samples, not codes).
            println!("{name}: {refused} of {flips} bit flips refused");
            // The offset table, damaged as the reader must notice: a chunk past the end, a chunk listed twice.
            let chunks = MetaData::read_from_file(data(&name), false).unwrap().headers[0].chunk_count;
            let entry = |b: &[u8], p: usize| u64::from_le_bytes(b[p..p + 8].try_into().unwrap());
            let table = (8..good.len() - 8)
                .find(|&p| entry(&good, p) == (p + 8 * chunks) as u64)
                .expect("an offset table followed by its chunks");
            for (j, offset, why) in
                [(1, good.len() as u64, "outside the file"), (chunks - 1, entry(&good, table), "comes twice")]
            {
                let mut bytes = good.clone();
                bytes[table + 8 * j..table + 8 * j + 8].copy_from_slice(&offset.to_le_bytes());
                std::fs::write(&path, &bytes).unwrap();
                let e = read_all(&path).expect_err("a damaged offset table");
                assert!(
                    matches!(e, FileErrorKind::Invalid(_)) && e.to_string().contains(why),
                    "{name}: entry {j}: {e}"
                );
            }
        }
    }

    #[test]
    fn a_data_window_the_chunks_cannot_hold_is_refused_before_allocating() {
        // Rec709_YC.exr, 610x406 in 13 PIZ chunks (378 kB), claiming 4 million pixels per line: 4.9 GB of pixels,
        // over 4096 times the chunks (the default Limits would refuse it too; this bound holds whatever they are).
        let mut bytes = std::fs::read(data("edge/exr_layout/Rec709_YC.exr")).unwrap();
        let at = bytes.windows(16).position(|w| w == b"dataWindow\0box2i").unwrap() + 21;
        bytes[at + 8..at + 12].copy_from_slice(&3_999_999i32.to_le_bytes()); // x max
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("wide.exr");
        std::fs::write(&path, &bytes).unwrap();
        let err = read_all(&path).unwrap_err().to_string();
        assert!(err.contains("cannot hold"), "{err}");
    }
}
