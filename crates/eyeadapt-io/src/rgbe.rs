//! Radiance RGBE (`.hdr`, `.pic`) reader: header (`FORMAT`, `EXPOSURE`, `PRIMARIES`), all eight orientation
//! strings, and new-style RLE, old-style RLE and flat scanlines (Ward, "Real Pixels", Graphics Gems II; Radiance
//! `ray/src/common/color.c`).

use crate::error::{invalid, FileErrorKind};
use crate::limits::Limits;
use eyeadapt_model::colour::Chromaticities;
use rayon::prelude::*;

/// A decoded RGBE file: pixels in file units (watts/sr/m² × exposure), top row first.
#[derive(Debug)]
pub struct Rgbe {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Linear RGB (or XYZ if `xyz`), row-major.
    pub pixels: Vec<[f32; 3]>,
    /// `FORMAT=32-bit_rle_xyze`: the pixels are CIE XYZ.
    pub xyz: bool,
    /// Product of the `EXPOSURE=` lines, if any.
    pub exposure: Option<f64>,
    /// `PRIMARIES=` if present and valid.
    pub primaries: Option<Chromaticities>,
    /// `PRIMARIES=` present but unusable (e.g. all zeros).
    pub primaries_ignored: bool,
    /// The resolution string, e.g. `-Y 512 +X 1024`.
    pub orientation: String,
    /// `flat`, `RLE` or `old RLE` (the first scanline's encoding).
    pub encoding: &'static str,
}

/// What an RGBE header says.
struct Header {
    xyz: bool,
    exposure: Option<f64>,
    primaries: Option<Chromaticities>,
    primaries_ignored: bool,
    /// The resolution string, as written.
    resolution: String,
    orientation: Orientation,
    /// Where the scanlines start.
    end: usize,
}

/// Width and height from the header at the start of `bytes` (the scanlines need not follow).
pub fn probe_size(bytes: &[u8]) -> Result<(usize, usize), FileErrorKind> {
    let h = header(bytes)?;
    Ok((h.orientation.width, h.orientation.height))
}

fn header(bytes: &[u8]) -> Result<Header, FileErrorKind> {
    let mut pos = 0;
    let mut line = || -> Result<&[u8], FileErrorKind> {
        let rest = &bytes[pos.min(bytes.len())..];
        let end = rest.iter().position(|&b| b == b'\n').ok_or_else(|| invalid("truncated RGBE header"))?;
        pos += end + 1;
        Ok(&rest[..end])
    };
    let magic = line()?;
    if !magic.starts_with(b"#?") {
        return Err(invalid("not a Radiance file (no #? magic)"));
    }
    let (mut xyz, mut exposure, mut primaries, mut primaries_ignored) = (false, None::<f64>, None, false);
    loop {
        let l = line()?;
        let l = String::from_utf8_lossy(l);
        let l = l.trim();
        if l.is_empty() {
            break;
        }
        if let Some(v) = l.strip_prefix("FORMAT=") {
            match v.trim() {
                "32-bit_rle_rgbe" => xyz = false,
                "32-bit_rle_xyze" => xyz = true,
                other => return Err(FileErrorKind::Unsupported(format!("RGBE FORMAT={other}"))),
            }
        } else if let Some(v) = l.strip_prefix("EXPOSURE=") {
            let e: f64 = v.trim().parse().map_err(|_| invalid(format!("bad EXPOSURE line '{l}'")))?;
            exposure = Some(exposure.unwrap_or(1.0) * e);
        } else if let Some(v) = l.strip_prefix("PRIMARIES=") {
            let p: Vec<f64> = v.split_whitespace().filter_map(|t| t.parse().ok()).collect();
            let c = (p.len() == 8).then(|| Chromaticities {
                red: [p[0], p[1]],
                green: [p[2], p[3]],
                blue: [p[4], p[5]],
                white: [p[6], p[7]],
            });
            match c.filter(Chromaticities::is_valid) {
                Some(c) => primaries = Some(c),
                None => primaries_ignored = true,
            }
        }
    }
    let resolution = String::from_utf8_lossy(line()?).trim().to_string();
    let orientation =
        Orientation::parse(&resolution).ok_or_else(|| invalid(format!("bad resolution line '{resolution}'")))?;
    Ok(Header { xyz, exposure, primaries, primaries_ignored, resolution, orientation, end: pos })
}

/// Decode a whole RGBE file held in memory.
pub fn decode(bytes: &[u8], limits: &Limits) -> Result<Rgbe, FileErrorKind> {
    let Header { xyz, exposure, primaries, primaries_ignored, resolution: res, orientation: orient, end: pos } =
        header(bytes)?;
    limits.check(orient.width, orient.height, 3)?;
    let mut out = Vec::new();
    out.try_reserve_exact(orient.width * orient.height)
        .map_err(|_| FileErrorKind::TooLarge(format!("cannot allocate {}x{}", orient.width, orient.height)))?;
    out.resize(orient.width * orient.height, [0.0f32; 3]);
    let data = &bytes[pos.min(bytes.len())..];
    let in_scanline = |s: usize| {
        move |e: FileErrorKind| match e {
            FileErrorKind::Invalid(why) => invalid(format!("scanline {s} of {}: {why}", orient.scans)),
            other => other,
        }
    };
    let encoding = match rle_starts(data, &orient) {
        // Every scanline new-style RLE, along rows: decoded in parallel, a row each, from where the index says.
        Some(starts) if orient.rows => {
            let table = Exponents::new();
            let (w, orient) = (orient.width, &orient);
            out.par_chunks_mut(w).enumerate().try_for_each_init(
                || vec![[0u8; 4]; w],
                |scan, (y, row)| {
                    let s = if orient.major_flip { orient.scans - 1 - y } else { y };
                    read_scanline(&mut &data[starts[s]..], scan).map_err(in_scanline(s))?;
                    for (p, rgbe) in scan.iter().enumerate() {
                        row[orient.index(s, p) - y * w] = table.to_float(*rgbe);
                    }
                    Ok::<(), FileErrorKind>(())
                },
            )?;
            "RLE"
        }
        // Flat or old-style RLE (whose lengths are known only by decoding), or scanlines along columns: in order.
        _ => {
            let table = Exponents::new();
            let mut scan = vec![[0u8; 4]; orient.scan_len];
            let mut encoding = "";
            let mut data = data;
            for s in 0..orient.scans {
                let enc = read_scanline(&mut data, &mut scan).map_err(in_scanline(s))?;
                if s == 0 {
                    encoding = enc;
                }
                for (p, rgbe) in scan.iter().enumerate() {
                    out[orient.index(s, p)] = table.to_float(*rgbe);
                }
            }
            encoding
        }
    };
    Ok(Rgbe {
        width: orient.width,
        height: orient.height,
        pixels: out,
        xyz,
        exposure,
        primaries,
        primaries_ignored,
        orientation: res,
        encoding,
    })
}

/// `2^(e - 136)` for every exponent byte `e`, 0 for `e = 0` (Radiance's black).
struct Exponents([f32; 256]);

impl Exponents {
    fn new() -> Self {
        Self(std::array::from_fn(|e| if e == 0 { 0.0 } else { 2f32.powi(e as i32 - 136) }))
    }

    /// Radiance's `colr_color`: `(m + 0.5) * 2^(e - 136)`, black where `e = 0`.
    #[inline]
    fn to_float(&self, [r, g, b, e]: [u8; 4]) -> [f32; 3] {
        let f = self.0[usize::from(e)];
        [r, g, b].map(|m| (f32::from(m) + 0.5) * f)
    }
}

/// Where each scanline starts in `data`, if every one is well-formed new-style RLE (its runs walked, not decoded),
/// so that the scanlines can be decoded in parallel; `None` otherwise: flat or old-style RLE scanlines, whose lengths
/// are known only by decoding, or broken data, which the decode in order then reports at its scanline.
fn rle_starts(data: &[u8], orient: &Orientation) -> Option<Vec<usize>> {
    let len = orient.scan_len;
    if !(8..0x8000).contains(&len) {
        return None;
    }
    let mut starts = Vec::with_capacity(orient.scans);
    let mut at = 0;
    for _ in 0..orient.scans {
        let head = data.get(at..at + 4)?;
        let stated = (usize::from(head[2]) << 8) | usize::from(head[3]);
        if !(head[0] == 2 && head[1] == 2 && head[2] & 0x80 == 0 && stated == len) {
            return None;
        }
        starts.push(at);
        at += 4;
        for _ in 0..4 {
            let mut x = 0;
            while x < len {
                let count = usize::from(*data.get(at)?);
                let (pixels, bytes) = if count > 128 { (count - 128, 1) } else { (count, count) };
                if pixels == 0 || x + pixels > len {
                    return None;
                }
                x += pixels;
                at += 1 + bytes;
            }
        }
        if at > data.len() {
            return None;
        }
    }
    Some(starts)
}

/// The resolution string: which axis the scanlines run along and in which direction.
struct Orientation {
    width: usize,
    height: usize,
    scans: usize,
    scan_len: usize,
    /// Scanlines run along x (the major axis is Y), as in `-Y H +X W`.
    rows: bool,
    major_flip: bool,
    minor_flip: bool,
}

impl Orientation {
    fn parse(s: &str) -> Option<Self> {
        let t: Vec<&str> = s.split_whitespace().collect();
        if t.len() != 4 {
            return None;
        }
        let axis = |a: &str| -> Option<(char, char)> {
            let mut c = a.chars();
            let (sign, ax) = (c.next()?, c.next()?);
            (c.next().is_none() && "+-".contains(sign) && "XY".contains(ax)).then_some((sign, ax))
        };
        let (major, minor) = (axis(t[0])?, axis(t[2])?);
        let (n_major, n_minor): (usize, usize) = (t[1].parse().ok()?, t[3].parse().ok()?);
        if major.1 == minor.1 || n_major == 0 || n_minor == 0 {
            return None;
        }
        let rows = major.1 == 'Y';
        let (width, height) = if rows { (n_minor, n_major) } else { (n_major, n_minor) };
        // Image y grows downwards: "-Y" walks down from the top; "+X" walks right.
        let flip = |(sign, ax): (char, char)| (ax == 'Y') == (sign == '+');
        Some(Self {
            width,
            height,
            scans: n_major,
            scan_len: n_minor,
            rows,
            major_flip: flip(major),
            minor_flip: flip(minor),
        })
    }

    fn index(&self, scan: usize, p: usize) -> usize {
        let s = if self.major_flip { self.scans - 1 - scan } else { scan };
        let q = if self.minor_flip { self.scan_len - 1 - p } else { p };
        let (x, y) = if self.rows { (q, s) } else { (s, q) };
        y * self.width + x
    }
}

fn take<'a>(data: &mut &'a [u8], n: usize) -> Result<&'a [u8], FileErrorKind> {
    if data.len() < n {
        return Err(invalid("truncated pixel data"));
    }
    let (head, tail) = data.split_at(n);
    *data = tail;
    Ok(head)
}

/// Read one scanline into `scan`; returns its encoding.
fn read_scanline(data: &mut &[u8], scan: &mut [[u8; 4]]) -> Result<&'static str, FileErrorKind> {
    let len = scan.len();
    let head = take(data, 4)?;
    if (8..0x8000).contains(&len) && head[0] == 2 && head[1] == 2 && head[2] & 0x80 == 0 {
        let stated = (usize::from(head[2]) << 8) | usize::from(head[3]);
        if stated != len {
            return Err(invalid(format!("RLE scanline length {stated}, expected {len}")));
        }
        for c in 0..4 {
            let mut x = 0;
            while x < len {
                let count = usize::from(take(data, 1)?[0]);
                if count > 128 {
                    let run = count - 128;
                    let v = take(data, 1)?[0];
                    if x + run > len {
                        return Err(invalid("RLE run past the end of the scanline"));
                    }
                    scan[x..x + run].iter_mut().for_each(|p| p[c] = v);
                    x += run;
                } else {
                    if count == 0 || x + count > len {
                        return Err(invalid("bad RLE literal count"));
                    }
                    for (p, &v) in scan[x..x + count].iter_mut().zip(take(data, count)?) {
                        p[c] = v;
                    }
                    x += count;
                }
            }
        }
        return Ok("RLE");
    }
    // Flat or old-style RLE: a pixel (1, 1, 1, n) repeats the previous one n << shift times.
    let (mut x, mut shift, mut old) = (0, 0u32, false);
    let mut px = [head[0], head[1], head[2], head[3]];
    loop {
        if px[0] == 1 && px[1] == 1 && px[2] == 1 {
            if x == 0 || shift > 24 {
                return Err(invalid("old-style RLE repeat without a pixel to repeat"));
            }
            let n = usize::from(px[3]) << shift;
            if x + n > len {
                return Err(invalid("old-style RLE run past the end of the scanline"));
            }
            let prev = scan[x - 1];
            scan[x..x + n].iter_mut().for_each(|p| *p = prev);
            x += n;
            shift += 8;
            old = true;
        } else {
            scan[x] = px;
            x += 1;
            shift = 0;
        }
        if x >= len {
            break;
        }
        let b = take(data, 4)?;
        px = [b[0], b[1], b[2], b[3]];
    }
    Ok(if old { "old RLE" } else { "flat" })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(res: &str, body: &[u8]) -> Vec<u8> {
        let mut v = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=2\nEXPOSURE=1.5\n\n{res}\n").into_bytes();
        v.extend_from_slice(body);
        v
    }

    #[test]
    fn flat_pixels_orientations_and_exposure() {
        // Two flat pixels, mantissa 128 exponent 129 -> (128.5) * 2^-7 = 1.00390625; second pixel black.
        let body = [128, 64, 32, 129, 0, 0, 0, 0];
        let img = decode(&file("-Y 1 +X 2", &body), &Limits::default()).unwrap();
        assert_eq!((img.width, img.height, img.encoding), (2, 1, "flat"));
        assert!((img.pixels[0][0] - 1.003_906_3).abs() < 1e-6);
        assert_eq!(img.pixels[1], [0.0; 3]);
        assert_eq!(img.exposure, Some(3.0));
        // "-X": right to left; "+Y 2 +X 1": bottom row first; transposed "+X 2 -Y 1".
        let flipped = decode(&file("-Y 1 -X 2", &body), &Limits::default()).unwrap();
        assert_eq!(flipped.pixels[0], [0.0; 3]);
        let up = decode(&file("+Y 2 +X 1", &body), &Limits::default()).unwrap();
        assert_eq!((up.width, up.height), (1, 2));
        assert_eq!(up.pixels[0], [0.0; 3], "the first scanline is the bottom row");
        let t = decode(&file("+X 2 -Y 1", &body), &Limits::default()).unwrap();
        assert_eq!((t.width, t.height), (2, 1));
        assert!(t.pixels[0][0] > 1.0);
    }

    #[test]
    fn new_rle_and_truncation() {
        // Width 8, each component a run of 8 (count 136).
        let mut body = vec![2, 2, 0, 8];
        for v in [10u8, 20, 30, 130] {
            body.extend_from_slice(&[136, v]);
        }
        let img = decode(&file("-Y 1 +X 8", &body), &Limits::default()).unwrap();
        assert_eq!(img.encoding, "RLE");
        let expect = (10.5f32) * 2f32.powi(130 - 136);
        assert!(img.pixels.iter().all(|p| (p[0] - expect).abs() < 1e-9));
        let cut = file("-Y 1 +X 8", &body[..body.len() - 1]);
        assert!(matches!(decode(&cut, &Limits::default()), Err(FileErrorKind::Invalid(_))));
        assert!(decode(&file("-Y 0 +X 8", &body), &Limits::default()).is_err());
        assert!(decode(&file("-Y 1 +Y 8", &body), &Limits::default()).is_err());
    }

    /// A new-style RLE scanline of width 8 whose red mantissas are `red`, literal then run; green, blue 0,
    /// exponent 129.
    fn rle_scanline(red: [u8; 3]) -> Vec<u8> {
        let mut v = vec![2, 2, 0, 8, 3, red[0], red[1], red[2], 133, red[2]];
        v.extend_from_slice(&[136, 0, 136, 0, 136, 129]);
        v
    }

    #[test]
    fn rle_scanlines_decoded_in_parallel_land_in_their_rows() {
        // 64 scanlines, each with its own red values: row by row in parallel after the index pass, in both vertical
        // orientations, the pixels are where the sequential order puts them.
        let red = |s: usize| [s as u8, (s + 1) as u8, 200 - s as u8];
        let body: Vec<u8> = (0..64).flat_map(|s| rle_scanline(red(s))).collect();
        let scale = 2f32.powi(129 - 136);
        for (res, row_of) in [("-Y 64 +X 8", (|s| s) as fn(usize) -> usize), ("+Y 64 +X 8", |s| 63 - s)] {
            let img = decode(&file(res, &body), &Limits::default()).unwrap();
            assert_eq!((img.width, img.height, img.encoding), (8, 64, "RLE"));
            for s in 0..64 {
                let row = &img.pixels[row_of(s) * 8..row_of(s) * 8 + 8];
                let r = red(s);
                let want = [r[0], r[1], r[2], r[2], r[2], r[2], r[2], r[2]];
                for (p, m) in row.iter().zip(want) {
                    assert_eq!(p[0], (f32::from(m) + 0.5) * scale, "{res}: scanline {s}");
                }
            }
        }
        // A run past the end of scanline 40: the decode in order names it, as before the index pass.
        let mut broken = body.clone();
        let at = 40 * rle_scanline([0; 3]).len() + 8;
        broken[at] = 137;
        let err = decode(&file("-Y 64 +X 8", &broken), &Limits::default()).unwrap_err().to_string();
        assert!(err.contains("scanline 40 of 64") && err.contains("run past the end"), "{err}");
    }

    #[test]
    fn old_rle_repeats_and_bad_primaries_are_ignored() {
        let mut v = b"#?RGBE\nPRIMARIES=0 0 0 0 0 0 0 0\n\n-Y 1 +X 5\n".to_vec();
        v.extend_from_slice(&[100, 100, 100, 128, 1, 1, 1, 4]);
        let img = decode(&v, &Limits::default()).unwrap();
        assert_eq!(img.encoding, "old RLE");
        assert!(img.pixels.iter().all(|p| p == &img.pixels[0]) && img.pixels[4][0] > 0.0);
        assert!(img.primaries.is_none() && img.primaries_ignored);
    }
}
