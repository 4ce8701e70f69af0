//! Portable Float Map reader: `PF` (RGB) and `Pf` (grey) with f32 samples, and their half-float variants `PH` / `Ph`
//! (PHM); either byte order (negative scale = little-endian), rows stored bottom-up, `#` comment lines in the header.

use crate::error::{invalid, FileErrorKind};
use crate::limits::Limits;

/// A decoded PFM: linear RGB, top row first.
#[derive(Debug)]
pub struct Pfm {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels, row-major, top row first.
    pub pixels: Vec<[f32; 3]>,
    /// `Pf`: one grey channel.
    pub grey: bool,
    /// Little-endian samples.
    pub little_endian: bool,
    /// Half-float samples (`PH`/`Ph`).
    pub half: bool,
}

/// What a PFM header says.
struct Header {
    grey: bool,
    half: bool,
    width: usize,
    height: usize,
    scale: f32,
    /// Where the samples start.
    end: usize,
}

/// Width and height from the header at the start of `bytes` (the samples need not follow).
pub fn probe_size(bytes: &[u8]) -> Result<(usize, usize), FileErrorKind> {
    let h = header(bytes)?;
    Ok((h.width, h.height))
}

fn header(bytes: &[u8]) -> Result<Header, FileErrorKind> {
    // Three whitespace-separated tokens after the magic, then exactly one whitespace byte.
    let mut pos = 0;
    let mut token = || -> Result<String, FileErrorKind> {
        loop {
            while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
                pos += 1;
            }
            if pos < bytes.len() && bytes[pos] == b'#' {
                while pos < bytes.len() && bytes[pos] != b'\n' {
                    pos += 1;
                }
            } else {
                break;
            }
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() && pos - start < 64 {
            pos += 1;
        }
        if start == pos {
            return Err(invalid("truncated PFM header"));
        }
        Ok(String::from_utf8_lossy(&bytes[start..pos]).into_owned())
    };
    let (grey, half) = match token()?.as_str() {
        "PF" => (false, false),
        "Pf" => (true, false),
        "PH" => (false, true),
        "Ph" => (true, true),
        other => return Err(invalid(format!("not a PFM (magic '{other}')"))),
    };
    let dim = |t: String| t.parse::<usize>().ok().filter(|&v| v > 0);
    let width = dim(token()?).ok_or_else(|| invalid("bad PFM width"))?;
    let height = dim(token()?).ok_or_else(|| invalid("bad PFM height"))?;
    let scale: f32 = token()?.parse().map_err(|_| invalid("bad PFM scale"))?;
    if scale == 0.0 || !scale.is_finite() {
        return Err(invalid("PFM scale must be finite and non-zero"));
    }
    pos += 1; // the single whitespace byte after the scale
    Ok(Header { grey, half, width, height, scale, end: pos })
}

/// Decode a PFM held in memory.
pub fn decode(bytes: &[u8], limits: &Limits) -> Result<Pfm, FileErrorKind> {
    let Header { grey, half, width, height, scale, end: pos } = header(bytes)?;
    let channels = if grey { 1 } else { 3 };
    limits.check(width, height, channels)?;
    let bytes_per_sample = if half { 2 } else { 4 };
    let need = width * height * channels * bytes_per_sample;
    let data = bytes.get(pos..).unwrap_or(&[]);
    if data.len() < need {
        return Err(invalid(format!("truncated PFM data: {} of {need} bytes", data.len())));
    }
    let little_endian = scale < 0.0;
    let sample = |i: usize| {
        if half {
            let b = [data[2 * i], data[2 * i + 1]];
            let bits = if little_endian { u16::from_le_bytes(b) } else { u16::from_be_bytes(b) };
            return half::f16::from_bits(bits).to_f32();
        }
        let b = [data[4 * i], data[4 * i + 1], data[4 * i + 2], data[4 * i + 3]];
        if little_endian {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    let mut pixels = Vec::new();
    pixels
        .try_reserve_exact(width * height)
        .map_err(|_| FileErrorKind::TooLarge(format!("cannot allocate {width}x{height}")))?;
    for y in (0..height).rev() {
        for x in 0..width {
            let i = (y * width + x) * channels;
            pixels.push(if grey { [sample(i); 3] } else { [sample(i), sample(i + 1), sample(i + 2)] });
        }
    }
    Ok(Pfm { width, height, pixels, grey, little_endian, half })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_byte_orders_and_bottom_up_rows() {
        let mut le = b"PF\n1 2\n-1.0\n".to_vec();
        for v in [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0] {
            le.extend_from_slice(&v.to_le_bytes());
        }
        let p = decode(&le, &Limits::default()).unwrap();
        assert_eq!(p.pixels, vec![[4.0, 5.0, 6.0], [1.0, 2.0, 3.0]], "bottom row is stored first");
        let mut be = b"Pf 2 1 1.0\n".to_vec();
        for v in [0.5f32, 0.25] {
            be.extend_from_slice(&v.to_be_bytes());
        }
        let p = decode(&be, &Limits::default()).unwrap();
        assert!(p.grey && !p.little_endian);
        assert_eq!(p.pixels, vec![[0.5; 3], [0.25; 3]]);
    }

    #[test]
    fn half_floats_and_comments() {
        // 1.0 = 0x3c00, 0.5 = 0x3800 in IEEE half.
        let mut v = b"Ph\n# a comment\n2 1\n-1.0\n".to_vec();
        v.extend_from_slice(&[0x00, 0x3c, 0x00, 0x38]);
        let p = decode(&v, &Limits::default()).unwrap();
        assert!(p.half && p.grey);
        assert_eq!(p.pixels, vec![[1.0; 3], [0.5; 3]]);
    }

    #[test]
    fn truncated_and_huge_files_are_errors() {
        assert!(decode(b"PF\n4 4\n-1\n\0\0\0\0", &Limits::default()).is_err());
        let huge = decode(b"PF\n100000 100000\n-1\n", &Limits::default());
        assert!(matches!(huge, Err(FileErrorKind::TooLarge(_))));
        assert!(decode(b"P6\n1 1\n255\n", &Limits::default()).is_err());
    }
}
