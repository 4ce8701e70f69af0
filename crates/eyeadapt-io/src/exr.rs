//! OpenEXR: every compression the `exr` crate decodes, scan-line and tiled (largest mip level), RGB(A), Y-only and
//! luminance/chroma parts, multi-part and multi-view files (a part by name, a view by name), data window within the
//! display window; and a half-float writer for display-linear output and adaptation maps.
//!
//! Luminance/chroma files (`Y` at every pixel, `RY` and `BY` subsampled 2×2) are read by our own scan-line reader
//! (`scanline`), because the `exr` crate (1.74) refuses subsampled channels while it validates headers, before
//! any block can be read. Of the routes open, this one keeps the build pure Rust and small: the crate's unvalidated
//! header parser and its decompressors are reused, and what is ours is the offset table and chunk walk, the
//! subsampled block layout, B44 (`b44`, where the crate's decoder mishandles subsampling) and the chroma
//! reconstruction (`yca`, OpenEXR's `RgbaInputFile` bit for bit). Binding OpenEXR's C library would add a system
//! dependency and `unsafe` code (which the workspace forbids); patching a vendored `exr` would mean carrying
//! changes through its validation, block and image layers. PIZ blocks, the usual compression of HDR photographs,
//! are decompressed by our own decoder (`piz`) for speed, the crate's output bit for bit. Everything else goes
//! through the crate's reader.

mod b44;
mod block;
mod layers;
mod piz;
mod scanline;
mod yca;

use crate::error::{invalid, FileErrorKind};
use crate::limits::Limits;
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use exr::prelude::*;
use eyeadapt_model::colour::Chromaticities;
use std::io::{Seek, Write};
use std::path::Path;

use layers::Pick;
pub use layers::{label as layer_label, list as layer_list, Layer, Reason, ADAPTATION_CHANNELS};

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
    /// The `chromaticities` attribute names the CIE XYZ primaries: the pixels are X, Y, Z.
    pub xyz: bool,
    /// The `chromaticities` attribute was there but unusable (e.g. all zeros), so it was ignored.
    pub chromaticities_ignored: bool,
    /// `whiteLuminance` attribute (cd/m² of RGB 1,1,1).
    pub white_luminance: Option<f32>,
    /// Compression of the part read.
    pub compression: String,
    /// Whether that part is tiled.
    pub tiled: bool,
    /// Channels of the part read, in file order.
    pub channels: Vec<String>,
    /// The channels used as R, G, B, as Y, or as Y, RY, BY.
    pub used: Vec<String>,
    /// The pixels were reconstructed from luminance and subsampled chroma.
    pub luminance_chroma: bool,
    /// Names of all parts (`""` where a part has no name).
    pub parts: Vec<String>,
    /// Index of the part read.
    pub part: usize,
    /// Views of the file: its `multiView` list, then the `view` attributes of its parts; empty if none.
    pub views: Vec<String>,
    /// The view read, where the file has views.
    pub view: Option<String>,
    /// Layers of the part read (of the view read), in file order (`layers`).
    pub layers: Vec<Layer>,
    /// Index in `layers` of the layer read.
    pub layer: usize,
    /// Why that layer was read.
    pub layer_reason: Reason,
    /// Data window (x, y, width, height).
    pub data_window: Window,
    /// Display window (x, y, width, height).
    pub display_window: Window,
}

/// What the exr crate says of a file that ends early ("reference to missing bytes", its name for an unexpected end).
const EXR_UNEXPECTED_END: &str = "reference to missing bytes";

fn exr_error(e: exr::error::Error) -> FileErrorKind {
    match e {
        exr::error::Error::NotSupported(what) => FileErrorKind::Unsupported(format!("OpenEXR {what}")),
        exr::error::Error::Invalid(what) if what == EXR_UNEXPECTED_END => {
            invalid("OpenEXR: truncated: the file ends before the data its header points to".to_string())
        }
        exr::error::Error::Io(io) if io.kind() != std::io::ErrorKind::UnexpectedEof => FileErrorKind::Io(io),
        other => invalid(format!("OpenEXR: {other}")),
    }
}

/// The view a channel belongs to, by OpenEXR's rule (`viewFromChannelName`, `ImfMultiView.cpp`): a name without a
/// period belongs to the default view (the first); otherwise its next-to-last component names the view if it is
/// one of them, and the channel belongs to no view if not.
fn channel_view<'v>(name: &str, views: &'v [String]) -> Option<&'v str> {
    let parts: Vec<&str> = name.split('.').collect();
    match parts.as_slice() {
        [_] => views.first().map(String::as_str),
        [.., view, _] => views.iter().find(|v| v == view).map(String::as_str),
        [] => None,
    }
}

/// A channel's name without its view component: `left.R` → `R`, `forward.left.u` → `forward.u`.
fn without_view(name: &str, view: &str) -> String {
    let mut parts: Vec<&str> = name.split('.').collect();
    if parts.len() >= 2 && parts[parts.len() - 2] == view {
        parts.remove(parts.len() - 2);
    }
    parts.join(".")
}

fn names(h: &Header) -> Vec<String> {
    h.channels.list.iter().map(|c| c.name.to_string()).collect()
}

fn multi_view(h: &Header) -> Option<Vec<String>> {
    let v: Vec<String> = h.own_attributes.multi_view_names.as_ref()?.iter().map(|t| t.to_string()).collect();
    (!v.is_empty()).then_some(v)
}

/// What to read of one part for `view` (`None`: the part's default view): the view read and the channels, as
/// (name without the view, name in the file) pairs.
fn view_channels(h: &Header, view: Option<&str>) -> (Option<String>, Vec<(String, String)>) {
    let all = names(h);
    match multi_view(h) {
        Some(views) => {
            let v = view.map(str::to_string).unwrap_or_else(|| views[0].clone());
            let chosen = all
                .iter()
                .filter(|n| channel_view(n, &views) == Some(v.as_str()))
                .map(|n| (without_view(n, &v), n.clone()));
            (Some(v.clone()), chosen.collect())
        }
        None => (
            h.own_attributes.view_name.as_ref().map(|t| t.to_string()),
            all.into_iter().map(|n| (n.clone(), n)).collect(),
        ),
    }
}

/// A part's layers and what to read of them.
struct Chosen {
    /// The view read, where the part has views.
    view: Option<String>,
    /// The part's layers (of that view).
    layers: Vec<Layer>,
    /// Index in `layers` of the layer read.
    layer: usize,
    /// Why that layer.
    reason: Reason,
    /// Its channels, by their names in the file.
    pick: Pick,
}

/// The layer of `h` to read for `view` ([`layers::choose`]), its channels with their names in the file.
fn pick_for_view(h: &Header, view: Option<&str>, layer: Option<&str>) -> std::result::Result<Chosen, FileErrorKind> {
    let (view, pairs) = view_channels(h, view);
    let short: Vec<String> = pairs.iter().map(|p| p.0.clone()).collect();
    let layers = layers::layers(&short);
    let (index, pick, reason) = layers::choose(&layers, layer)?;
    let full = |s: &str| pairs.iter().find(|p| p.0 == s).map(|p| p.1.clone()).unwrap_or_default();
    Ok(Chosen { view, layers, layer: index, reason, pick: pick.renamed(full) })
}

/// Whether part `h` holds `view`: in its `multiView` list, or as its `view` attribute.
fn holds_view(h: &Header, view: &str) -> bool {
    match multi_view(h) {
        Some(views) => views.iter().any(|v| v == view),
        None => h.own_attributes.view_name.as_ref().is_some_and(|v| v == view),
    }
}

/// All views of the file, in order of appearance.
fn all_views(meta: &MetaData) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for h in &meta.headers {
        let own = h.own_attributes.view_name.as_ref().map(|t| vec![t.to_string()]);
        for v in multi_view(h).or(own).unwrap_or_default() {
            if !out.contains(&v) {
                out.push(v);
            }
        }
    }
    out
}

/// The parts for a message: their names, an unnamed part as `#INDEX (unnamed)`.
fn part_list(parts: &[String]) -> String {
    let named: Vec<String> = parts
        .iter()
        .enumerate()
        .map(|(i, n)| if n.is_empty() { format!("#{i} (unnamed)") } else { format!("'{n}'") })
        .collect();
    named.join(", ")
}

/// The part to read and its layer: `part` by name, else for `view` the first part that holds it, else the first part
/// that is not deep and holds `layer` (any picture if none is asked for).
fn choose(meta: &MetaData, parts: &[String], select: &Select) -> std::result::Result<(usize, Chosen), FileErrorKind> {
    let (part, view, layer) = (select.part, select.view, select.layer);
    let views = all_views(meta);
    let list = |v: &[String]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    if let Some(v) = view {
        if !views.iter().any(|x| x == v) {
            return Err(FileErrorKind::NoSuchSelection(format!("no view named '{v}' (views: {})", list(&views))));
        }
    }
    let deep = |i: usize| match parts[i].as_str() {
        "" => FileErrorKind::Unsupported(format!("deep data (part {i})")),
        name => FileErrorKind::Unsupported(format!("deep data (part {i} '{name}')")),
    };
    let in_part = |i: usize, e: FileErrorKind| match e {
        FileErrorKind::Unsupported(why) => FileErrorKind::Unsupported(format!("part {i} has {why}")),
        other => other,
    };
    if let Some(p) = part {
        let i = parts.iter().position(|n| n == p).ok_or_else(|| {
            FileErrorKind::NoSuchSelection(format!("no part named '{p}' (parts: {})", part_list(parts)))
        })?;
        let h = &meta.headers[i];
        if let Some(v) = view.filter(|v| !holds_view(h, v)) {
            return Err(invalid(format!("part '{p}' does not hold view '{v}'")));
        }
        if h.deep {
            return Err(deep(i));
        }
        return pick_for_view(h, view, layer).map(|c| (i, c)).map_err(|e| in_part(i, e));
    }
    let candidates: Vec<usize> =
        (0..meta.headers.len()).filter(|&i| view.is_none_or(|v| holds_view(&meta.headers[i], v))).collect();
    let chosen = |i: usize| pick_for_view(&meta.headers[i], view, layer);
    if let Some(found) =
        candidates.iter().filter(|&&i| !meta.headers[i].deep).find_map(|&i| chosen(i).ok().map(|c| (i, c)))
    {
        return Ok(found);
    }
    if let Some(&i) = candidates.iter().find(|&&i| chosen(i).is_ok()) {
        return Err(deep(i));
    }
    match (layer, candidates.as_slice()) {
        (_, [i]) => Err(chosen(*i).map(|_| ()).map_err(|e| in_part(*i, e)).unwrap_err()),
        (Some(l), _) => {
            // A part that has the layer says why it cannot be read (it holds no picture).
            let holds = |e: &FileErrorKind| matches!(e, FileErrorKind::NoSuchSelection(m) if m.contains(" holds "));
            if let Some(e) = candidates.iter().filter_map(|&i| chosen(i).err()).find(holds) {
                return Err(e);
            }
            let mut all: Vec<String> = Vec::new();
            for &i in &candidates {
                let (_, pairs) = view_channels(&meta.headers[i], view);
                let short: Vec<String> = pairs.into_iter().map(|p| p.0).collect();
                all.extend(layers::layers(&short).iter().map(|l| l.display_name().to_string()));
            }
            all.sort();
            all.dedup();
            Err(FileErrorKind::NoSuchSelection(format!("no part has a layer named '{l}' (layers: {})", all.join(", "))))
        }
        (None, _) => Err(FileErrorKind::Unsupported("no part with R, G, B or Y channels".into())),
    }
}

/// What to read: the part by name, the view by name, the layer by name, and the window.
#[derive(Clone, Copy, Debug, Default)]
pub struct Select<'a> {
    /// The part, by name (default: the first with RGB or Y channels, of `view` if given).
    pub part: Option<&'a str>,
    /// The view, by name (default: the part's default view).
    pub view: Option<&'a str>,
    /// The layer, by its name or its last components (default: as [`Reason`] orders them).
    pub layer: Option<&'a str>,
    /// Display or data window.
    pub crop: Crop,
}

/// Each part's name, "" for a part without one.
fn part_names(meta: &MetaData) -> Vec<String> {
    meta.headers
        .iter()
        .map(|h| h.own_attributes.layer_name.as_ref().map(|t| t.to_string()).unwrap_or_default())
        .collect()
}

/// The size [`decode`] gives for `select`, from the file's headers alone: the display window, or the data window
/// with [`Crop::Data`] (or where the two are the same).
pub fn probe_size(path: &Path, select: Select) -> std::result::Result<(usize, usize), FileErrorKind> {
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(exr_error)?;
    let parts = part_names(&meta);
    let (index, _) = choose(&meta, &parts, &select)?;
    let header = &meta.headers[index];
    let display = header.shared_attributes.display_window.size;
    Ok(if select.crop == Crop::Data {
        (header.layer_size.width(), header.layer_size.height())
    } else {
        (display.width(), display.height())
    })
}

/// Decode one part of an OpenEXR file (see [`Select`]).
pub fn decode(path: &Path, select: Select, limits: &Limits) -> std::result::Result<Exr, FileErrorKind> {
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(exr_error)?;
    let parts = part_names(&meta);
    let (index, chosen) = choose(&meta, &parts, &select)?;
    let Chosen { view, layers, layer, reason, pick } = chosen;
    let header = &meta.headers[index];
    for h in meta.headers.iter() {
        limits.check(h.layer_size.width(), h.layer_size.height(), h.channels.list.len())?;
    }
    let dw = header.shared_attributes.display_window;
    limits.check(dw.size.width(), dw.size.height(), 3)?;

    let (lw, lh) = (header.layer_size.width(), header.layer_size.height());
    // No codec stores more than MAX_COMPRESSION_RATIO raw bytes per stored byte: a header claiming more pixels than
    // the file could hold is refused before the pixels are allocated (OpenEXR's memory_DOS files: 355 bytes that
    // asked for 1.2 GB).
    let raw = (lw as u64).saturating_mul(lh as u64).saturating_mul(header.channels.bytes_per_pixel as u64);
    let stored = std::fs::metadata(path)?.len();
    if raw > stored.saturating_mul(scanline::MAX_COMPRESSION_RATIO) {
        return Err(invalid(format!(
            "OpenEXR: a {lw}x{lh} data window needs {raw} bytes of pixels, more than {stored} stored bytes can hold"
        )));
    }
    let chroma = header.shared_attributes.chromaticities;
    let (data, used, luminance_chroma) = if scanline::is_subsampled(header) {
        let (rgb, yc) = read_subsampled(path, &meta, index, &pick, chroma)?;
        (rgb, pick.names(), yc)
    } else {
        // Full-resolution luminance with chroma is not what OpenEXR writes; its luminance is read as grey.
        let pick = match pick {
            Pick::Yc { y, .. } => Pick::Grey(y),
            p => p,
        };
        (read_with_exr(path, &meta, index, &pick)?, pick.names(), false)
    };
    if data.len() != lw * lh {
        return Err(invalid("channel sample count does not match the data window"));
    }

    let origin = header.own_attributes.layer_position;
    let display_window = (dw.position.x(), dw.position.y(), dw.size.width(), dw.size.height());
    let data_window = (origin.x(), origin.y(), lw, lh);
    let (width, height, pixels) = if select.crop == Crop::Data || display_window == data_window {
        (lw, lh, data)
    } else {
        let (dx, dy, w, h) = display_window;
        if w == 0 || h == 0 {
            return Err(invalid("empty display window"));
        }
        let mut px = crate::limits::black_pixels(w * h)?;
        for y in 0..lh {
            let ty = i64::from(origin.y()) + y as i64 - i64::from(dy);
            if !(0..h as i64).contains(&ty) {
                continue;
            }
            for x in 0..lw {
                let tx = i64::from(origin.x()) + x as i64 - i64::from(dx);
                if (0..w as i64).contains(&tx) {
                    px[ty as usize * w + tx as usize] = data[y * lw + x];
                }
            }
        }
        (w, h, px)
    };
    let chromaticities = chroma.map(|c| Chromaticities {
        red: [c.red.x().into(), c.red.y().into()],
        green: [c.green.x().into(), c.green.y().into()],
        blue: [c.blue.x().into(), c.blue.y().into()],
        white: [c.white.x().into(), c.white.y().into()],
    });
    let xyz = chromaticities.is_some_and(|c| {
        let near = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4;
        near(c.red, [1.0, 0.0]) && near(c.green, [0.0, 1.0]) && near(c.blue, [0.0, 0.0])
    });
    Ok(Exr {
        width,
        height,
        pixels,
        chromaticities: chromaticities.filter(|c| !xyz && c.is_valid()),
        xyz,
        chromaticities_ignored: chromaticities.is_some_and(|c| !xyz && !c.is_valid()),
        white_luminance: header.own_attributes.white_luminance,
        compression: header.compression.to_string(),
        tiled: matches!(header.blocks, BlockDescription::Tiles(_)),
        channels: names(header),
        used,
        luminance_chroma,
        parts,
        part: index,
        views: all_views(&meta),
        view,
        layers,
        layer,
        layer_reason: reason,
        data_window,
        display_window,
    })
}

/// Blocks decompressed at a time, per thread: enough to keep every thread busy between the copies of the batches
/// into the frame (the next batch's chunks are read from the file meanwhile), few enough that the blocks in memory
/// stay well below the frame (32 PIZ blocks of 32 lines: a third of a 16.8 MP frame, and the next batch still
/// compressed; the read's peak is far below the filter's).
const BLOCKS_PER_THREAD: usize = 16;

/// Data-window RGB of part `index` through the `exr` crate's block layer. Chunks are read in file order, decompressed
/// in parallel on the caller's rayon pool (each block converted to RGB on its thread, then copied in); tiled
/// parts give their largest level. Not the crate's own parallel reader: it builds a thread pool for every file,
/// which ignores `--threads`, aborts the process on a decoder panic (here the panic reaches [`crate::read`]'s
/// `catch_unwind`) and goes on decompressing after an early error has returned (found by `fuzz/read`).
fn read_with_exr(
    path: &Path,
    meta: &MetaData,
    index: usize,
    pick: &Pick,
) -> std::result::Result<Vec<[f32; 3]>, FileErrorKind> {
    use exr::block::chunk::Chunk;
    use rayon::prelude::*;

    if meta.headers.iter().any(|h| h.deep) {
        return Err(FileErrorKind::Unsupported("multi-part files with deep parts".into()));
    }
    let header = &meta.headers[index];
    let list = &header.channels.list;
    let wanted: Vec<usize> = pick
        .names()
        .iter()
        .map(|n| list.iter().position(|c| c.name == *n.as_str()).ok_or_else(|| invalid(format!("no channel {n}"))))
        .collect::<std::result::Result<_, _>>()?;
    let (w, h) = (header.layer_size.width(), header.layer_size.height());
    let file = std::io::BufReader::new(std::fs::File::open(path)?);
    let reader = exr::block::read(file, false).map_err(exr_error)?;
    let file_meta = reader.meta_data().clone();
    let mut chunks = reader
        .filter_chunks(false, |_, tile, block| block.layer == index && tile.level_index == Vec2(0, 0))
        .map_err(exr_error)?;
    let mut pixels = crate::limits::black_pixels(w * h)?;
    let batch = BLOCKS_PER_THREAD * rayon::current_num_threads();
    let mut next_batch = || -> std::result::Result<Vec<Chunk>, FileErrorKind> {
        chunks.by_ref().take(batch).collect::<exr::error::Result<_>>().map_err(exr_error)
    };
    let decode = |compressed: Vec<Chunk>| -> std::result::Result<Vec<BlockPixels>, FileErrorKind> {
        compressed
            .into_par_iter()
            .map(|c| block_pixels(&decompress_chunk(c, &file_meta)?, header, &wanted, (w, h)))
            .collect()
    };
    // The next batch of chunks is read from the file while this one is decompressed.
    let mut compressed = next_batch()?;
    while !compressed.is_empty() {
        let (blocks, next) = rayon::join(|| decode(compressed), &mut next_batch);
        copy_blocks(&mut pixels, w, blocks?);
        compressed = next?;
    }
    if wanted.len() == 1 {
        pixels.iter_mut().for_each(|p| *p = [p[0]; 3]);
    }
    Ok(pixels)
}

/// A chunk decompressed: PIZ by our decoder ([`piz`], about twice as fast as the crate's), everything else (and PIZ
/// stored raw, in parts with subsampled channels, or on a big-endian machine) by the `exr` crate.
fn decompress_chunk(
    chunk: exr::block::chunk::Chunk,
    meta: &MetaData,
) -> std::result::Result<exr::block::UncompressedBlock, FileErrorKind> {
    use exr::block::chunk::CompressedBlock;
    use exr::block::{BlockIndex, UncompressedBlock};
    let header = meta.headers.get(chunk.layer_index).ok_or_else(|| invalid("OpenEXR: chunk of no part"))?;
    let data = match &chunk.compressed_block {
        CompressedBlock::ScanLine(b) => &b.compressed_pixels_le,
        CompressedBlock::Tile(t) => &t.compressed_pixels_le,
        _ => return UncompressedBlock::decompress_chunk(chunk, meta, false).map_err(exr_error),
    };
    let indices = header.get_block_data_indices(&chunk.compressed_block).map_err(exr_error)?;
    let bounds = header.get_absolute_block_pixel_coordinates(indices).map_err(exr_error)?;
    bounds.validate(Some(header.layer_size)).map_err(exr_error)?;
    let (width, lines) = (bounds.size.width(), bounds.size.height());
    let ours = header.compression == Compression::PIZ
        && cfg!(target_endian = "little")
        && header.channels.list.iter().all(|c| c.sampling == Vec2(1, 1))
        && data.len() != width * lines * header.channels.bytes_per_pixel;
    if !ours {
        return UncompressedBlock::decompress_chunk(chunk, meta, false).map_err(exr_error);
    }
    let words: Vec<usize> = header.channels.list.iter().map(|c| c.sample_type.bytes_per_sample() / 2).collect();
    let data = piz::decompress(data, width, lines, &words)?;
    let index = BlockIndex {
        layer: chunk.layer_index,
        pixel_position: bounds.position.to_usize("block position").map_err(exr_error)?,
        level: indices.level_index,
        pixel_size: bounds.size,
    };
    Ok(UncompressedBlock { index, data })
}

/// The pixels of one decompressed block: where its rectangle lies in the data window, and its RGB row by row.
struct BlockPixels {
    x: usize,
    y: usize,
    width: usize,
    rgb: Vec<[f32; 3]>,
}

impl BlockPixels {
    /// The row below the block's last.
    fn end(&self) -> usize {
        self.y + self.rgb.len() / self.width
    }

    /// Copy into `rows`, the rows of the data window (`w` pixels wide) from row `first` on.
    fn copy_into(&self, rows: &mut [[f32; 3]], first: usize, w: usize) {
        for (r, row) in self.rgb.chunks_exact(self.width).enumerate() {
            rows[(self.y - first + r) * w + self.x..][..self.width].copy_from_slice(row);
        }
    }
}

/// Copy decoded blocks (inside the data window, `w` pixels wide: [`block_pixels`] checks) into it on all threads:
/// sorted by their first row, blocks are grouped while their rows overlap (the tiles of one tile row), and the
/// groups, disjoint runs of rows, are copied in parallel (copied on one thread, the other threads sat idle between
/// batches). The frame's pages are already in: [`crate::limits::black_pixels`] wrote them.
fn copy_blocks(pixels: &mut [[f32; 3]], w: usize, mut blocks: Vec<BlockPixels>) {
    use rayon::prelude::*;
    blocks.sort_by_key(|b| b.y); // stable: blocks of the same rows stay in file order, the later one written last
    let mut jobs = Vec::new();
    let (mut rest, mut at, mut start) = (pixels, 0, 0);
    while start < blocks.len() {
        let (y, mut end, mut next) = (blocks[start].y, blocks[start].end(), start + 1);
        while next < blocks.len() && blocks[next].y < end {
            end = end.max(blocks[next].end());
            next += 1;
        }
        let (_, tail) = std::mem::take(&mut rest).split_at_mut((y - at) * w);
        let (rows, tail) = tail.split_at_mut((end - y) * w);
        jobs.push((y, rows, &blocks[start..next]));
        (rest, at, start) = (tail, end, next);
    }
    jobs.into_par_iter().for_each(|(y, rows, group)| group.iter().for_each(|b| b.copy_into(rows, y, w)));
}

/// The lines of the `wanted` channels (R, G, B or one grey) of a decompressed block as RGB (black where a channel is
/// missing). Runs on the decoding thread; half floats are converted a line at a time (F16C where the CPU has it).
fn block_pixels(
    block: &exr::block::UncompressedBlock,
    header: &Header,
    wanted: &[usize],
    (w, h): (usize, usize),
) -> std::result::Result<BlockPixels, FileErrorKind> {
    use exr::meta::attribute::SampleType;
    use half::slice::HalfFloatSliceExt;
    let outside = || invalid("OpenEXR block outside the data window");
    let (x, y) = (block.index.pixel_position.x(), block.index.pixel_position.y());
    let (bw, bh) = (block.index.pixel_size.width(), block.index.pixel_size.height());
    if x.checked_add(bw).is_none_or(|e| e > w) || y.checked_add(bh).is_none_or(|e| e > h) || bw == 0 {
        return Err(outside());
    }
    let mut rgb = vec![[0.0f32; 3]; bw * bh];
    let (mut halves, mut floats) = (Vec::new(), Vec::new());
    for line in block.lines(&header.channels) {
        let Some(k) = wanted.iter().position(|&c| c == line.location.channel) else { continue };
        let (lx, ly, n) = (line.location.position.x(), line.location.position.y(), line.location.sample_count);
        if !(x..x + bw).contains(&lx) || !(y..y + bh).contains(&ly) || lx + n > x + bw {
            return Err(outside());
        }
        let row = &mut rgb[(ly - y) * bw + lx - x..][..n];
        let bytes = line.value;
        match header.channels.list[line.location.channel].sample_type {
            SampleType::F16 => {
                halves.clear();
                halves.extend(bytes.chunks_exact(2).map(|b| half::f16::from_ne_bytes([b[0], b[1]])));
                floats.resize(halves.len(), 0.0);
                halves.convert_to_f32_slice(&mut floats);
                row.iter_mut().zip(&floats).for_each(|(p, &v)| p[k] = v);
            }
            SampleType::F32 => row.iter_mut().zip(bytes.chunks_exact(4)).for_each(|(p, b)| {
                p[k] = f32::from_ne_bytes([b[0], b[1], b[2], b[3]]);
            }),
            SampleType::U32 => row.iter_mut().zip(bytes.chunks_exact(4)).for_each(|(p, b)| {
                p[k] = u32::from_ne_bytes([b[0], b[1], b[2], b[3]]) as f32;
            }),
        }
    }
    Ok(BlockPixels { x, y, width: bw, rgb })
}

/// Data-window RGB of a scan-line part with subsampled channels, through [`scanline`]; luminance/chroma is
/// reconstructed by [`yca`]. Returns whether it was.
fn read_subsampled(
    path: &Path,
    meta: &MetaData,
    index: usize,
    pick: &Pick,
    chroma: Option<exr::meta::attribute::Chromaticities>,
) -> std::result::Result<(Vec<[f32; 3]>, bool), FileErrorKind> {
    let header = &meta.headers[index];
    let list = &header.channels.list;
    let find = |n: &str| list.iter().position(|c| c.name == *n).ok_or_else(|| invalid(format!("no channel {n}")));
    let sampling = |i: usize| (list[i].sampling.x(), list[i].sampling.y());
    match pick {
        Pick::Yc { y, ry, by } => {
            let y = find(y)?;
            let chroma_channels: Vec<usize> =
                [ry, by].iter().flat_map(|c| c.as_deref().map(find)).collect::<std::result::Result<_, _>>()?;
            for &i in std::iter::once(&y).chain(&chroma_channels) {
                let want = if i == y { (1, 1) } else { (2, 2) };
                if sampling(i) != want {
                    let (sx, sy) = sampling(i);
                    return Err(FileErrorKind::Unsupported(format!(
                        "luminance/chroma with {} sampled {sx}x{sy} (only Y at 1x1 with RY, BY at 2x2 is read)",
                        list[i].name
                    )));
                }
            }
            let yw = match chroma {
                Some(c) => yca::luminance_weights([c.red, c.green, c.blue, c.white].map(|v| [v.x(), v.y()]))
                    .ok_or_else(|| invalid("OpenEXR: chromaticities give no luminance weights"))?,
                None => yca::luminance_weights([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06], [0.3127, 0.3290]])
                    .ok_or_else(|| invalid("Rec. 709 luminance weights"))?,
            };
            let wanted: Vec<usize> = std::iter::once(y).chain(chroma_channels.iter().copied()).collect();
            let mut s = scanline::read(path, meta, index, &wanted)?.into_iter();
            let luminance = s.next().ok_or_else(|| invalid("no luminance"))?;
            let (w, h) = (luminance.width, luminance.height);
            let zeros = || vec![0.0f32; (w / 2) * (h / 2)];
            // A missing RY or BY reads as 0, OpenEXR's fill value for them.
            let mut next =
                |present: bool| if present { s.next().map(|c| c.values).unwrap_or_else(zeros) } else { zeros() };
            let (ry, by) = (next(ry.is_some()), next(by.is_some()));
            Ok((yca::to_rgb(w, h, &luminance.values, &ry, &by, yw), true))
        }
        Pick::Rgb(_) | Pick::Grey(_) => {
            let wanted: Vec<usize> = pick.names().iter().map(|n| find(n)).collect::<std::result::Result<_, _>>()?;
            if let Some(&i) = wanted.iter().find(|&&i| sampling(i) != (1, 1)) {
                let (sx, sy) = sampling(i);
                return Err(FileErrorKind::Unsupported(format!(
                    "OpenEXR channel {} sampled {sx}x{sy} (only luminance/chroma RY, BY are read subsampled)",
                    list[i].name
                )));
            }
            let s = scanline::read(path, meta, index, &wanted)?;
            let n = header.layer_size.area();
            let v = |k: usize, i: usize| s[k.min(s.len() - 1)].values[i];
            Ok(((0..n).map(|i| [v(0, i), v(1, i), v(2, i)]).collect(), false))
        }
    }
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
    chromaticities: Option<Chromaticities>,
) -> std::result::Result<(), FileErrorKind> {
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
        .into_iter()
        .map(|(name, v)| {
            let data =
                if half { FlatSamples::F16(v.into_iter().map(f16::from_f32).collect()) } else { FlatSamples::F32(v) };
            AnyChannel::new(name, data)
        })
        .collect();
    let attributes = LayerAttributes { white_luminance, ..LayerAttributes::default() };
    let layer = exr::image::Layer::new((width, height), attributes, Encoding::SMALL_LOSSLESS, AnyChannels::sort(list));
    let mut image = Image::from_layer(layer);
    image.attributes.chromaticities = chromaticities.map(|c| {
        let xy = |[x, y]: [f64; 2]| Vec2(x as f32, y as f32);
        exr::meta::attribute::Chromaticities {
            red: xy(c.red),
            green: xy(c.green),
            blue: xy(c.blue),
            white: xy(c.white),
        }
    });
    image.write().non_parallel().to_buffered(out).map_err(exr_error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_data::{data, files};

    #[test]
    fn block_reader_matches_the_exr_crate_bit_for_bit() {
        // Every compression, scan lines and tiles (mip-mapped: the largest level), a multi-part file; `true` marks
        // the tiled ones.
        let corpus = [
            ("edge/exr_openexr_tests/v1.7.test.planar.exr", false), // NONE
            ("edge/exr_displaywindow/imagers_cropping_datawindow_differs.exr", false), // RLE
            ("stills/exr_codecs/office_comp_zips.exr", false),
            ("stills/exr_codecs/tahoe128_zip.exr", false),
            ("stills/exr_codecs/office_comp_dwab_piz.exr", false),
            ("stills/exr_codecs/tahoe128_pxr24.exr", false),
            ("stills/exr_codecs/tahoe128_b44.exr", false),
            ("stills/exr_codecs/tahoe128_b44a.exr", false),
            ("stills/exr_codecs/tahoe128_dwaa.exr", false),
            ("stills/exr_codecs/tahoe128_dwab.exr", false),
            ("stills/exr_codecs/office_comp_dwab_v2.exr", false),
            ("stills/exr/Garden.exr", true),
            ("edge/exr_layout/ColorCodedLevels.exr", true),
            ("edge/exr_layout/PeriodicPattern.exr", true),
            ("edge/exr_layout/oiio_multipart-preview.exr", false),
        ];
        let full_only = [
            ("stills/exr_codecs/office_comp_dwaa_v1.exr", false),
            ("stills/exr_codecs/office_comp_rle.exr", false),
            ("stills/exr/KernerEnvLatLong.exr", true),
            ("stills/exr/Bonita.exr", true),
            ("stills/exr/Cannon.exr", false),
            ("edge/exr_multipart_sequence/multipart.0001.exr", false),
        ];
        let tiled: Vec<&str> = corpus.iter().chain(&full_only).filter(|f| f.1).map(|f| f.0).collect();
        let names = |list: &[(&'static str, bool)]| list.iter().map(|f| f.0).collect::<Vec<_>>();
        for (f, path) in files(&names(&corpus), &names(&full_only)) {
            let select = Select { crop: Crop::Data, ..Default::default() };
            let ours = decode(&path, select, &Limits::default()).unwrap_or_else(|e| panic!("{f}: {e}"));
            assert_eq!(ours.tiled, tiled.contains(&f.as_str()), "{f}: tiled");
            let image = read()
                .no_deep_data()
                .largest_resolution_level()
                .all_channels()
                .all_layers()
                .all_attributes()
                .non_parallel()
                .from_file(&path)
                .unwrap();
            let layer = &image.layer_data[ours.part];
            for (k, name) in ours.used.iter().enumerate() {
                let c = layer.channel_data.list.iter().find(|c| c.name == *name.as_str()).unwrap();
                let theirs: Vec<f32> = c.sample_data.values_as_f32().collect();
                let k = if ours.used.len() == 1 { 0 } else { k };
                assert!(
                    ours.pixels.iter().map(|p| p[k].to_bits()).eq(theirs.iter().map(|v| v.to_bits())),
                    "{f}: channel {name}"
                );
            }
        }
    }

    #[test]
    fn a_data_window_the_file_cannot_hold_is_refused_before_allocating() {
        // Regression: 355 bytes whose header asks for a 100663297x1 window of 8 bytes per pixel made the reader
        // allocate 1.2 GB before failing on the chunks (peak memory of the edge sweep).
        let path = data("edge/exr_damaged_openexr/memory_DOS_2.1");
        let e = decode(&path, Select::default(), &Limits::default()).unwrap_err();
        assert!(e.to_string().contains("more than 355 stored bytes can hold"), "{e}");
    }
}
