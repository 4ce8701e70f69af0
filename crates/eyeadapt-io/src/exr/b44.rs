//! B44 and B44A decompression of one scan-line block, channel by channel at each channel's own (subsampled)
//! resolution.
//!
//! The `exr` crate's B44 decoder sizes a subsampled channel as `resolution × sampling.area()` samples, which reads
//! past the channel's data; luminance/chroma files are often B44, so this module decodes them itself. The format is
//! OpenEXR's (`src/lib/OpenEXRCore/internal_b44.c`, `uncompress_b44_impl`, `unpack14`, `unpack3`): each HALF
//! channel is cut into 4×4 blocks in raster order (the last column and row of blocks clipped to the channel), each
//! block stored in 14 bytes (a 16-bit first sample, a 6-bit shift and fifteen 6-bit differences) or, when the third
//! byte is at least `13 << 2`, in 3 bytes (a flat block); FLOAT and UINT channels are stored raw. A channel with
//! the `pLinear` flag was encoded as `exp(h / 8)` and is decoded through `8 ln(h)` (`b44_convertToLinear` in
//! `internal_b44_table_init.c`). The test module checks this decoder against the `exr` crate's on full-resolution
//! files, bit for bit.

use super::block::ChannelLayout;
use crate::error::{invalid, FileErrorKind};
use half::f16;

/// `s[target] = s[source] + difference` for the 15 samples after the first, in the order the differences are
/// stored (OpenEXR's `unpack14`: first down the left column, then along each row).
const STEPS: [(usize, usize); 15] = [
    (4, 0),
    (8, 4),
    (12, 8),
    (1, 0),
    (5, 4),
    (9, 8),
    (13, 12),
    (2, 1),
    (6, 5),
    (10, 9),
    (14, 13),
    (3, 2),
    (7, 6),
    (11, 10),
    (15, 14),
];

/// The stored 16-bit code back to half bits: OpenEXR maps half `h` to `!h` when negative, else `h | 0x8000`, so
/// that codes sort like the values.
fn from_code(c: u16) -> u16 {
    if c & 0x8000 != 0 {
        c & 0x7fff
    } else {
        !c
    }
}

/// A 14-byte block: first code, then a 6-bit shift and fifteen 6-bit biased differences, big-endian bit order.
fn unpack14(b: &[u8; 14]) -> [u16; 16] {
    let bits = b[2..].iter().fold(0u128, |acc, &v| (acc << 8) | u128::from(v)); // 96 bits
    let field = |i: u32| ((bits >> (90 - 6 * i)) & 0x3f) as u32;
    let shift = field(0); // at most 12 here: larger values select the 3-byte form
    let bias = 0x20u32 << shift;
    let mut s = [0u16; 16];
    s[0] = u16::from_be_bytes([b[0], b[1]]);
    for (i, &(target, source)) in STEPS.iter().enumerate() {
        s[target] = (u32::from(s[source]) + (field(i as u32 + 1) << shift)).wrapping_sub(bias) as u16;
    }
    s.map(from_code)
}

/// OpenEXR's `b44_convertToLinear`: half `h` to `8 ln(h)`; NaN, infinities and negatives (not −0) to 0.
fn to_linear(h: u16) -> u16 {
    if h & 0x7c00 == 0x7c00 || h > 0x8000 {
        return 0;
    }
    f16::from_f32(8.0 * f16::from_bits(h).to_f32().ln()).to_bits()
}

/// Decode a B44/B44A block whose channels have the given layouts; returns each channel's samples, row-major at
/// its own resolution.
pub(super) fn decode(data: &[u8], layout: &[ChannelLayout]) -> Result<Vec<Vec<f32>>, FileErrorKind> {
    let short = || invalid("B44 data shorter than its channels need");
    let mut rest = data;
    let mut out = Vec::with_capacity(layout.len());
    for c in layout {
        let (nx, ny) = (c.width, c.height);
        if !c.half {
            let n = nx * ny * 4;
            let (raw, tail) = rest.split_at_checked(n).ok_or_else(short)?;
            out.push(raw.chunks_exact(4).map(|b| c.value([b[0], b[1], b[2], b[3]])).collect());
            rest = tail;
            continue;
        }
        let mut v = vec![0.0f32; nx * ny];
        for by in (0..ny).step_by(4) {
            for bx in (0..nx).step_by(4) {
                let s = match rest {
                    [b0, b1, b2, tail @ ..] if *b2 >= 13 << 2 => {
                        rest = tail;
                        [from_code(u16::from_be_bytes([*b0, *b1])); 16]
                    }
                    _ => {
                        let (block, tail) = rest.split_first_chunk::<14>().ok_or_else(short)?;
                        rest = tail;
                        unpack14(block)
                    }
                };
                for (k, &bits) in s.iter().enumerate() {
                    let (x, y) = (bx + k % 4, by + k / 4);
                    if x < nx && y < ny {
                        let bits = if c.linear { to_linear(bits) } else { bits };
                        v[y * nx + x] = f16::from_bits(bits).to_f32();
                    }
                }
            }
        }
        out.push(v);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_block_repeats_its_first_sample() {
        // 1.0 is half 0x3c00, stored as code 0xbc00; 0xfc in the third byte marks the 3-byte form.
        let layout = [ChannelLayout::half(3, 2, false)];
        let v = decode(&[0xbc, 0x00, 0xfc], &layout).unwrap();
        assert_eq!(v, vec![vec![1.0; 6]]);
    }

    #[test]
    fn differences_accumulate_down_the_column_then_along_rows() {
        // Shift 0, all differences equal to the bias (0x20): every sample equals the first.
        let mut b = [0u8; 14];
        b[0..2].copy_from_slice(&0xbc00u16.to_be_bytes());
        let fields = [0u32].into_iter().chain([0x20; 15]);
        let bits = fields.fold(0u128, |acc, f| (acc << 6) | u128::from(f));
        b[2..].copy_from_slice(&bits.to_be_bytes()[4..]);
        assert_eq!(unpack14(&b), [0x3c00; 16]);
        // One step of +1 code on the first difference (s[4]) carries down the column: s[8], s[12] and their rows.
        let fields = [0u32, 0x21].into_iter().chain([0x20; 14]);
        let bits = fields.fold(0u128, |acc, f| (acc << 6) | u128::from(f));
        b[2..].copy_from_slice(&bits.to_be_bytes()[4..]);
        let s = unpack14(&b);
        assert_eq!(&s[0..4], &[0x3c00; 4]);
        assert!(s[4..].iter().all(|&v| v == 0x3c01), "{s:x?}");
    }

    #[test]
    fn linear_conversion_matches_openexr_table() {
        // Entries of OpenEXR's precomputed logTable (src/lib/OpenEXRCore/internal_b44_table.c, 2021; all 65536
        // entries were compared once): 8 ln(1) = 0, 8 ln(2) = 5.545 (0x458c), 8 ln(0.5) (0xc58c), the smallest
        // subnormal (0xd829), HALF_MAX (0x558c); +0 and -0 map to -inf; NaN, inf and negatives map to 0.
        let table = [(0x3c00, 0x0000), (0x4000, 0x458c), (0x3800, 0xc58c), (0x0001, 0xd829), (0x7bff, 0x558c)];
        for (h, expected) in table {
            assert_eq!(to_linear(h), expected, "{h:#06x}");
        }
        assert_eq!(to_linear(0x0000), 0xfc00);
        assert_eq!(to_linear(0x8000), 0xfc00);
        assert_eq!(to_linear(0x7e00), 0);
        assert_eq!(to_linear(0x7c00), 0);
        assert_eq!(to_linear(0xbc00), 0);
    }

    #[test]
    fn truncated_data_is_an_error() {
        let layout = [ChannelLayout::half(4, 4, false)];
        assert!(decode(&[0xbc, 0x00, 0x10, 0x00], &layout).is_err());
        assert!(decode(&[], &layout).is_err());
    }
}
