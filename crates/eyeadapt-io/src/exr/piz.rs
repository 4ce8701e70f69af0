//! OpenEXR's PIZ decompression (OpenEXR's `ImfPizCompressor.cpp`, `ImfHuf.cpp`, `ImfWav.cpp`): a bitmap of the
//! 16-bit values present and its reverse lookup table, a canonical Huffman code with a run-length symbol, and a
//! 2-D Haar-like wavelet per channel. Ours, not the `exr` crate's, for speed: its Huffman decoder reads a byte at a
//! time and builds a 16 K-entry table of enum values for every block (a third of the time of a 1080p sequence went
//! there); this one decodes from a 64-bit window through a 16 K-entry table of plain integers. Its output is the crate's,
//! bit for bit (tests below, on every PIZ file of the test data), and a damaged block is an error, never a panic.

use crate::error::{invalid, FileErrorKind};

/// Values per 16-bit word.
const VALUES: usize = 1 << 16;

/// Bytes of the bitmap of values present.
const BITMAP_BYTES: usize = VALUES / 8;

/// Decompress a PIZ block of `width × lines` pixels whose channels (in file order, none subsampled) hold `words[c]`
/// 16-bit words a sample (1 for half, 2 for float and uint), into OpenEXR's layout: line by line, each channel's
/// samples of the line, little-endian.
pub(super) fn decompress(data: &[u8], width: usize, lines: usize, words: &[usize]) -> Result<Vec<u8>, FileErrorKind> {
    let damaged = |what: &str| invalid(format!("OpenEXR: damaged PIZ block ({what})"));
    let per_line = words.iter().try_fold(0usize, |sum, w| sum.checked_add(w.checked_mul(width)?));
    let total = per_line.and_then(|n| n.checked_mul(lines)).ok_or_else(|| damaged("size"))?;
    if total == 0 {
        return Ok(Vec::new());
    }
    let per_line = total / lines;
    let mut rest = data;
    let min = usize::from(u16::from_le_bytes(take(&mut rest).ok_or_else(|| damaged("bitmap range"))?));
    let max = usize::from(u16::from_le_bytes(take(&mut rest).ok_or_else(|| damaged("bitmap range"))?));
    if min >= BITMAP_BYTES || max >= BITMAP_BYTES {
        return Err(damaged("bitmap range"));
    }
    let mut bitmap = [0u8; BITMAP_BYTES];
    if min <= max {
        let (bits, tail) = rest.split_at_checked(max - min + 1).ok_or_else(|| damaged("bitmap"))?;
        bitmap[min..=max].copy_from_slice(bits);
        rest = tail;
    }
    let (lut, max_value) = reverse_lookup(&bitmap);
    let length = i32::from_le_bytes(take(&mut rest).ok_or_else(|| damaged("length"))?);
    let length = usize::try_from(length).map_err(|_| damaged("length"))?;
    let coded = rest.get(..length).unwrap_or(rest);

    let mut values = huffman(coded, total).map_err(damaged)?;
    let starts: Vec<usize> = words.iter().scan(0, |s, &w| Some(std::mem::replace(s, *s + w * width * lines))).collect();
    for (&w, &start) in words.iter().zip(&starts) {
        let channel = &mut values[start..start + w * width * lines];
        for offset in 0..w {
            let (v, size, step) = (&mut channel[offset..], (width, lines), (w, w * width));
            if max_value < 1 << 14 {
                wavelet_decode::<true>(v, size, step);
            } else {
                wavelet_decode::<false>(v, size, step);
            }
        }
    }

    // Interleave the channels line by line, each value through the lookup table.
    let mut out = with_room(2 * total).map_err(damaged)?;
    out.resize(2 * total, 0u8);
    for (y, line) in out.chunks_exact_mut(2 * per_line).enumerate() {
        let mut line = line.chunks_exact_mut(2);
        for (&w, &start) in words.iter().zip(&starts) {
            for (&v, o) in values[start + y * w * width..][..w * width].iter().zip(line.by_ref()) {
                o.copy_from_slice(&lut[usize::from(v)].to_le_bytes());
            }
        }
    }
    Ok(out)
}

/// An empty vector with room for `n` values, or an error where the memory cannot be had (the size comes from the
/// file: an allocation failure would abort the process).
fn with_room<T>(n: usize) -> Result<Vec<T>, &'static str> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| "larger than the memory")?;
    Ok(v)
}

/// The first `N` bytes of `rest`, taken off it.
fn take<const N: usize>(rest: &mut &[u8]) -> Option<[u8; N]> {
    let (head, tail) = rest.split_first_chunk::<N>()?;
    *rest = tail;
    Some(*head)
}

/// The values present, in increasing order (0 always, OpenEXR's encoder leaves it out of the bitmap): the
/// wavelet's value `k` stands for the `k`-th of them.
fn reverse_lookup(bitmap: &[u8; BITMAP_BYTES]) -> (Vec<u16>, usize) {
    let mut lut = Vec::with_capacity(VALUES);
    lut.push(0u16);
    for (byte, &bits) in bitmap.iter().enumerate() {
        if bits == 0 {
            continue;
        }
        for bit in 0..8 {
            let v = byte * 8 + bit;
            if v != 0 && bits & (1 << bit) != 0 {
                lut.push(v as u16);
            }
        }
    }
    // Values past the last present read 0 (OpenEXR's table is zero-filled), and any u16 indexes the table.
    let max = lut.len() - 1;
    lut.resize(VALUES, 0);
    (lut, max)
}

/// Symbols with a code, and their code lengths.
type Lengths = Vec<(u32, u8)>;

/// Longest code length of OpenEXR's Huffman coder.
const MAX_CODE: usize = 58;

/// Bits of the direct lookup table: codes up to this length decode in one lookup, longer ones by a search over
/// the canonical code's lengths.
const TABLE_BITS: usize = 14;

/// The canonical Huffman code of a block: per code length its first code and where its symbols start in `symbols`.
struct Code {
    /// Lowest code of each length (codes of one length are consecutive, in increasing order of symbol).
    first: [u64; MAX_CODE + 1],
    /// Number of codes of each length.
    count: [usize; MAX_CODE + 1],
    /// Index into `symbols` of the first symbol of each length.
    offset: [usize; MAX_CODE + 1],
    /// Symbols ordered by code length, then value.
    symbols: Vec<u32>,
    /// `symbol << 8 | length` for the codes of up to [`TABLE_BITS`] bits, indexed by the next [`TABLE_BITS`] bits of
    /// the stream; 0 where a longer code starts, or no code.
    table: Vec<u32>,
}

impl Code {
    /// The canonical code of OpenEXR's `hufCanonicalCodeTable` from the code length of each symbol `lo..`: lengths
    /// from longest to shortest take consecutive codes, each length starting at half the code after the longer
    /// ones, so a shorter code (padded with zeros) is numerically above every longer one.
    fn new(lengths: &Lengths) -> Result<Self, &'static str> {
        let mut count = [0usize; MAX_CODE + 1];
        for &(_, l) in lengths {
            count[usize::from(l)] += 1;
        }
        let mut first = [0u64; MAX_CODE + 1];
        let (mut next, mut odd) = (0u64, false);
        for l in (1..=MAX_CODE).rev() {
            // An odd number of codes at and below a length (a code the halving drops) makes the last of them a
            // prefix of the first shorter code: lengths no Huffman coder gives (OpenEXR refuses most such tables).
            if odd && count[l] > 0 {
                return Err("code table");
            }
            first[l] = next;
            odd |= (next + count[l] as u64) % 2 == 1;
            next = (next + count[l] as u64) >> 1;
        }
        let mut offset = [0usize; MAX_CODE + 1];
        for l in 2..=MAX_CODE {
            offset[l] = offset[l - 1] + count[l - 1];
        }
        let mut symbols = vec![0u32; offset[MAX_CODE] + count[MAX_CODE]];
        let mut fill = offset;
        for &(s, l) in lengths {
            let l = usize::from(l);
            if l > 0 {
                symbols[fill[l]] = s;
                fill[l] += 1;
            }
        }
        let mut table = vec![0u32; 1 << TABLE_BITS];
        for l in 1..=MAX_CODE {
            // A code that does not fit its length: the lengths over-subscribe the code space.
            if count[l] > 0 && (first[l] + count[l] as u64 - 1) >> l != 0 {
                return Err("code table");
            }
            if l > TABLE_BITS {
                continue;
            }
            for k in 0..count[l] {
                let code = (first[l] + k as u64) as usize;
                let entry = symbols[offset[l] + k] << 8 | l as u32;
                table[code << (TABLE_BITS - l)..(code + 1) << (TABLE_BITS - l)].fill(entry);
            }
        }
        Ok(Self { first, count, offset, symbols, table })
    }

    /// The symbol and length of a code of up to [`TABLE_BITS`] at the top of `window`.
    #[inline(always)]
    fn short(&self, window: u64) -> Option<(u32, usize)> {
        let entry = self.table[(window >> (64 - TABLE_BITS)) as usize];
        (entry != 0).then_some((entry >> 8, (entry & 0xff) as usize))
    }

    /// The symbol and length of a longer code at the top of `window` (all 64 bits read).
    fn long(&self, window: u64) -> Option<(u32, usize)> {
        (TABLE_BITS + 1..=MAX_CODE).find_map(|l| {
            let k = (window >> (64 - l)).checked_sub(self.first[l])? as usize;
            (k < self.count[l]).then(|| (self.symbols[self.offset[l] + k], l))
        })
    }
}

/// A stream of bits, first bit the highest of the first byte, read through a 64-bit window: `window` holds the next
/// `held` bits at its top, refilled (without branches) to at least 56 before each code.
struct Bits {
    /// The stream and 8 zero bytes (so that every refill reads 8 bytes).
    bytes: Vec<u8>,
    /// The byte after those in `window`.
    next: usize,
    window: u64,
    held: usize,
}

impl Bits {
    fn new(stream: &[u8]) -> Self {
        let mut bytes = Vec::with_capacity(stream.len() + 8);
        bytes.extend_from_slice(stream);
        bytes.extend_from_slice(&[0; 8]);
        let mut bits = Self { bytes, next: 0, window: 0, held: 0 };
        bits.refill();
        bits
    }

    /// Bits read so far.
    #[inline(always)]
    fn position(&self) -> usize {
        8 * self.next - self.held
    }

    #[inline(always)]
    fn refill(&mut self) {
        let at = self.next.min(self.bytes.len() - 8);
        let word = u64::from_be_bytes(self.bytes[at..at + 8].try_into().expect("8 bytes"));
        self.window |= word >> self.held;
        let whole = (63 - self.held) / 8;
        self.next += whole;
        self.held += 8 * whole;
    }

    /// The 64 bits from the current position on (zeros past the end): for the rare codes longer than the window
    /// holds after a refill.
    fn peek_all(&self) -> u64 {
        let (byte, shift) = (self.position() / 8, self.position() % 8);
        let at = byte.min(self.bytes.len() - 8);
        let high = if at == byte { u64::from_be_bytes(self.bytes[at..at + 8].try_into().expect("8 bytes")) } else { 0 };
        high << shift | self.bytes.get(byte + 8).copied().map_or(0, u64::from) >> (8 - shift)
    }

    /// Skip `n` bits (past the window's: a long code, the window is read afresh).
    #[inline(always)]
    fn consume(&mut self, n: usize) {
        if n <= self.held {
            self.window <<= n;
            self.held -= n;
        } else {
            let to = self.position() + n;
            (self.next, self.window, self.held) = (to / 8, 0, 0);
            self.refill();
            self.window <<= to % 8;
            self.held -= to % 8;
        }
    }
}

/// OpenEXR's Huffman stream (`hufUncompress`): a 20-byte header (lowest and highest symbol, table size, number of
/// coded bits, a spare word), the packed code lengths, then the codes. The highest symbol is the run-length code: it
/// is followed by 8 bits, how many more copies of the value before it follow. The stream must give exactly `count`
/// values.
fn huffman(data: &[u8], count: usize) -> Result<Vec<u16>, &'static str> {
    let mut rest = data;
    let mut word = || take::<4>(&mut rest).map(u32::from_le_bytes).ok_or("header");
    let (lo, hi, _table_size, bit_count, _spare) = (word()?, word()?, word()?, word()?, word()?);
    let (lo, hi, bit_count) = (lo as usize, hi as usize, bit_count as usize);
    if lo > VALUES || hi > VALUES {
        return Err("symbol range");
    }
    let (lengths, table_bytes) = code_lengths(rest, lo, hi)?;
    let coded = &rest[table_bytes..];
    if bit_count.div_ceil(8) > coded.len() {
        return Err("shorter than its bit count");
    }
    // At most 255 values per 9 bits (a 1-bit run code and its count) and one per bit: checked before the values'
    // memory is taken.
    if count > (bit_count / 9 + 1) * 255 + bit_count {
        return Err("more values than its bits can hold");
    }
    let mut out = with_room(count)?;
    let code = Code::new(&lengths)?;
    let run = hi as u32;
    let mut bits = Bits::new(&coded[..bit_count.div_ceil(8)]);
    while bits.position() < bit_count {
        let (symbol, length) = match code.short(bits.window) {
            Some(found) => found,
            None => code.long(bits.peek_all()).ok_or("invalid code")?,
        };
        bits.consume(length);
        if symbol == run {
            bits.refill();
            let repeat = (bits.window >> 56) as usize;
            bits.consume(8);
            if bits.position() > bit_count {
                return Err("run past the end");
            }
            let &last = out.last().ok_or("run before any value")?;
            if out.len() + repeat > count {
                return Err("too many values");
            }
            out.extend(std::iter::repeat_n(last, repeat));
        } else {
            if out.len() == count {
                return Err("too many values");
            }
            out.push(u16::try_from(symbol).map_err(|_| "invalid symbol")?);
        }
        bits.refill();
    }
    if bits.position() > bit_count {
        Err("code past the end")
    } else if out.len() == count {
        Ok(out)
    } else {
        Err("too few values")
    }
}

/// A code length of 63 is a long run of zero lengths (8 more bits, plus this), 59-62 a short run (the length minus
/// 57).
const SHORTEST_LONG_RUN: usize = 6;

/// The code lengths of symbols `lo..=hi` (`hufUnpackEncTable`): 6 bits each, first bit highest, with runs of
/// unused symbols; returns the symbols with a code, with their lengths, and the bytes the table took.
fn code_lengths(data: &[u8], lo: usize, hi: usize) -> Result<(Lengths, usize), &'static str> {
    let mut at = 0;
    // `n` (at most 8) bits from bit `at`: they lie in two bytes.
    let mut read = |n: usize| {
        if at + n > 8 * data.len() {
            return Err("code table past the end");
        }
        let byte = |i: usize| u32::from(data.get(i).copied().unwrap_or(0));
        let pair = byte(at / 8) << 8 | byte(at / 8 + 1);
        let v = ((pair << (at % 8)) & 0xffff) >> (16 - n);
        at += n;
        Ok(v as usize)
    };
    let mut lengths = Vec::new();
    let mut symbol = lo;
    while symbol <= hi {
        let l = read(6)?;
        let skip = match l {
            63 => read(8)? + SHORTEST_LONG_RUN,
            59..=62 => l - 57,
            _ => {
                if l > 0 {
                    lengths.push((symbol as u32, l as u8));
                }
                1
            }
        };
        if symbol + skip > hi + 1 {
            return Err("code table longer than its symbols");
        }
        symbol += skip;
    }
    Ok((lengths, at.div_ceil(8)))
}

/// `wdec14`: the inverse of the 14-bit wavelet step on a pair (low, high), in 16-bit signed arithmetic.
#[inline]
fn unpair14(l: u16, h: u16) -> (u16, u16) {
    let (l, h) = (i32::from(l as i16), i32::from(h as i16));
    let a = l + (h & 1) + (h >> 1);
    (a as i16 as u16, (a - h) as i16 as u16)
}

/// `wdec16`: the inverse of the 16-bit (modular) wavelet step on a pair (low, high).
#[inline]
fn unpair16(l: u16, h: u16) -> (u16, u16) {
    let (m, d) = (i32::from(l), i32::from(h));
    let b = (m - (d >> 1)) & 0xffff;
    let a = (d + b - 0x8000) & 0xffff;
    (a as u16, b as u16)
}

/// `wav2Decode`: undo the 2-D wavelet of an `nx × ny` array whose element `(x, y)` is at `x * ox + y * oy` in `v`,
/// from the coarsest level to the finest.
/// `FOURTEEN`: every value is below 2^14 (OpenEXR's choice of step from the largest value present).
fn wavelet_decode<const FOURTEEN: bool>(v: &mut [u16], (nx, ny): (usize, usize), (ox, oy): (usize, usize)) {
    let unpair = if FOURTEEN { unpair14 } else { unpair16 };
    let n = nx.min(ny);
    let mut p = 1;
    while p <= n {
        p <<= 1;
    }
    p >>= 1;
    let mut p2 = p;
    p >>= 1;
    while p >= 1 {
        let (ox1, oy1, ox2, oy2) = (ox * p, oy * p, ox * p2, oy * p2);
        let mut py = 0;
        // The last full pair of rows starts at ny - p2, of columns at nx - p2 (pairs p2 apart).
        let (ey, ex) = (oy * (ny - p2), ox * (nx - p2));
        while py <= ey {
            let mut px = py;
            while px <= py + ex {
                let (p01, p10) = (px + ox1, px + oy1);
                let p11 = p10 + ox1;
                let (i00, i10) = unpair(v[px], v[p10]);
                let (i01, i11) = unpair(v[p01], v[p11]);
                (v[px], v[p01]) = unpair(i00, i01);
                (v[p10], v[p11]) = unpair(i10, i11);
                px += ox2;
            }
            if nx & p != 0 {
                let p10 = px + oy1;
                (v[px], v[p10]) = unpair(v[px], v[p10]);
            }
            py += oy2;
        }
        if ny & p != 0 {
            let mut px = py;
            while px <= py + ex {
                let p01 = px + ox1;
                (v[px], v[p01]) = unpair(v[px], v[p01]);
                px += ox2;
            }
        }
        p2 = p;
        p >>= 1;
    }
}

#[cfg(test)]
mod tests {
    use crate::test_data::{data, root};
    use exr::block::chunk::{Chunk, CompressedBlock};
    use exr::block::UncompressedBlock;
    use exr::meta::MetaData;
    use exr::prelude::Compression;
    use std::path::{Path, PathBuf};

    /// Every OpenEXR file under `dir`, recursively.
    fn exr_files(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                exr_files(&p, out);
            } else if p.extension().is_some_and(|e| e == "exr") {
                out.push(p);
            }
        }
    }

    /// The PIZ chunks of a file the crate's block reader opens (none for other files).
    fn piz_chunks(path: &Path) -> Option<(MetaData, Vec<Chunk>)> {
        let reader = exr::block::read(std::io::BufReader::new(std::fs::File::open(path).ok()?), false).ok()?;
        let meta = reader.meta_data().clone();
        if !meta.headers.iter().any(|h| h.compression == Compression::PIZ && !h.deep) {
            return None;
        }
        let chunks = reader.all_chunks(false).ok()?.filter_map(Result::ok);
        let piz = chunks.filter(|c| meta.headers[c.layer_index].compression == Compression::PIZ).collect();
        Some((meta, piz))
    }

    fn pixels(chunk: &mut Chunk) -> &mut Vec<u8> {
        match &mut chunk.compressed_block {
            CompressedBlock::ScanLine(b) => &mut b.compressed_pixels_le,
            CompressedBlock::Tile(t) => &mut t.compressed_pixels_le,
            _ => unreachable!("deep parts are not PIZ-read"),
        }
    }

    #[test]
    fn every_piz_block_of_the_data_decodes_as_the_exr_crate_decodes_it() {
        let mut files = Vec::new();
        exr_files(&root().dir, &mut files);
        files.sort();
        let (mut blocks, mut with_files, mut bytes) = (0, 0, 0);
        for f in &files {
            let Some((meta, chunks)) = piz_chunks(f) else { continue };
            with_files += 1;
            for chunk in chunks {
                let theirs = UncompressedBlock::decompress_chunk(chunk.clone(), &meta, false);
                let ours = super::super::decompress_chunk(chunk, &meta);
                match (theirs, ours) {
                    (Ok(t), Ok(o)) => {
                        assert!(t.data == o.data && t.index == o.index, "{}: a block differs", f.display());
                        blocks += 1;
                        bytes += o.data.len();
                    }
                    (Ok(_), Err(e)) => panic!("{}: the crate decodes a block we refuse: {e}", f.display()),
                    (Err(_), _) => {}
                }
            }
        }
        // Measured: on the full data 619 blocks (81 MB decoded) in 43 files; on the corpus 153 blocks (13 MB) in 14 files.
        let (min_files, min_blocks, min_bytes) = if root().full { (40, 600, 50 << 20) } else { (12, 140, 12 << 20) };
        assert!(with_files >= min_files && blocks >= min_blocks, "{blocks} PIZ blocks in {with_files} files");
        assert!(bytes > min_bytes, "{bytes} bytes");
    }

    #[test]
    fn many_values_and_float_channels_decode_as_the_exr_crate_decodes_them() {
        // What the photographs may not reach: over 2^14 distinct values (the 16-bit wavelet), a skewed spread of
        // them (codes longer than the lookup table), f32 channels (two words a sample) beside a half one, and odd
        // sizes (the wavelet's odd rows and columns).
        use exr::prelude::*;
        let (w, h) = (517, 75);
        let mut seed = 11u64;
        let mut next = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        // A ramp through 2^15 bit patterns a block, plus noise that is mostly 0 and now and then large.
        let spread: Vec<u16> =
            (0..w * h).map(|i| ((i % (32 * w)) * 2 + (3000.0 * next().powi(12)) as usize) as u16).collect();
        let floats: Vec<f32> = (0..w * h).map(|i| (i as f32 * 1e-3).sin() * 100.0).collect();
        let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::from_vec(vec![
            AnyChannel::new("A", FlatSamples::F16(spread.iter().map(|&b| f16::from_bits(b)).collect())),
            AnyChannel::new("B", FlatSamples::F32(floats)),
            AnyChannel::new("G", FlatSamples::F16(spread.iter().map(|&b| f16::from_bits(b / 7)).collect())),
        ]);
        let encoding =
            Encoding { compression: Compression::PIZ, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };
        let layer = Layer::new((w, h), LayerAttributes::default(), encoding, AnyChannels::sort(list));
        let mut file = std::io::Cursor::new(Vec::new());
        Image::from_layer(layer).write().non_parallel().to_buffered(&mut file).unwrap();
        file.set_position(0);
        let reader = exr::block::read(file, false).unwrap();
        let meta = reader.meta_data().clone();
        let mut blocks = 0;
        for chunk in reader.all_chunks(false).unwrap() {
            let chunk = chunk.unwrap();
            let theirs = UncompressedBlock::decompress_chunk(chunk.clone(), &meta, false).unwrap();
            let ours = super::super::decompress_chunk(chunk, &meta).unwrap();
            assert!(theirs.data == ours.data, "block {blocks} differs");
            blocks += 1;
        }
        assert_eq!(blocks, h.div_ceil(32));
    }

    #[test]
    fn impossible_sizes_and_code_tables_are_refused_before_any_work() {
        // Codes "0" and "00" (lengths 1 and 2): the canonical code of such lengths is not prefix-free.
        assert!(super::Code::new(&vec![(5, 1), (6, 2)]).is_err());
        assert!(super::Code::new(&vec![(5, 1), (6, 2), (7, 2)]).is_ok());
        // An empty block; one whose size overflows; one asking for 2^40 values of 80 coded bits (refused before the
        // values' memory is taken, which a test run without 8 TB shows by passing).
        assert!(super::decompress(&[], 0, 7, &[2]).unwrap().is_empty());
        assert!(super::decompress(&[0; 64], usize::MAX / 2, 3, &[2, 1]).is_err());
        let mut block = vec![1u8, 0, 0, 0, 36, 0, 0, 0]; // an empty bitmap range (1..=0), 36 bytes of Huffman stream
        block.extend([0u32, 1, 0, 80, 0].iter().flat_map(|v| v.to_le_bytes())); // symbols 0..=1, 80 bits
        block.extend([0u8; 16]);
        let e = super::decompress(&block, 1 << 20, 1 << 20, &[1]).unwrap_err();
        assert!(e.to_string().contains("more values than its bits can hold"), "{e}");
    }

    #[test]
    fn damaged_piz_blocks_are_errors_not_panics() {
        let path = data("stills/exr_codecs/office_comp_dwab_piz.exr");
        let (meta, chunks) = piz_chunks(&path).expect("a PIZ file");
        let mut seed = 7u64;
        let (mut refused, mut tries) = (0, 0);
        for chunk in chunks.iter().take(8) {
            let n = pixels(&mut chunk.clone()).len();
            for cut in [0, 1, 3, 10, 20, 40, n / 2, n.saturating_sub(1)] {
                let mut c = chunk.clone();
                pixels(&mut c).truncate(cut);
                tries += 1;
                refused += usize::from(super::super::decompress_chunk(c, &meta).is_err());
            }
            for _ in 0..200 {
                let mut c = chunk.clone();
                let p = pixels(&mut c);
                for _ in 0..4 {
                    seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                    let at = (seed >> 33) as usize % p.len();
                    p[at] ^= 1 << ((seed >> 29) & 7);
                }
                tries += 1;
                // Flipped bits in the wavelet data decode to other pixels; in the tables and codes they are errors.
                refused += usize::from(super::super::decompress_chunk(c, &meta).is_err());
            }
        }
        // Measured: 1,417 of 1,664 refused.
        assert!(refused > tries / 2, "{refused} of {tries} damaged blocks refused");
    }
}
