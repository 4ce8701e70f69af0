//! AV1 temporal units as the track of an MP4 file ([`super::mp4_file`]), by the AV1 binding of AOMedia's "AV1 Codec
//! ISO Media File Format": `av01` with `av1C` and a `colr` box of type `nclx`.
//!
//! Each sample is one temporal unit without its temporal delimiter OBU (the binding's rule); the first key frame's
//! sequence header OBU is also the `av1C`'s configuration OBU. The mastering display and content light levels
//! travel in the bitstream, as metadata OBUs that rav1e writes.

use super::mp4_file::Mp4File;
use anyhow::{Context, Result};
use mp4_atom::{Av01, Av1c, Codec, Colr, Visual};
use std::path::{Path, PathBuf};

/// H.273 code points of the `colr` box: primaries, transfer, matrix, full range.
#[derive(Clone, Copy, Debug)]
pub struct Colour {
    /// ColourPrimaries.
    pub primaries: u16,
    /// TransferCharacteristics.
    pub transfer: u16,
    /// MatrixCoefficients.
    pub matrix: u16,
    /// Full-range codes.
    pub full_range: bool,
}

/// An AV1 MP4 being written under a temporary name.
pub struct Muxer {
    file: Mp4File,
    colour: Colour,
    /// The `av1C` header (4 bytes, from the encoder) and the sequence header OBU of the first key frame.
    av1c: [u8; 4],
    sequence_header: Vec<u8>,
}

/// The OBUs of a temporal unit: (type, the whole OBU). AV1 spec, 5.3: a header byte (type in bits 6-3, extension
/// flag bit 2, has-size flag bit 1), an extension byte if flagged, a LEB128 size if flagged.
fn obus(mut data: &[u8]) -> Result<Vec<(u8, &[u8])>> {
    let mut out = Vec::new();
    while let Some(&header) = data.first() {
        let kind = (header >> 3) & 0x0f;
        let mut at = 1 + usize::from(header & 0x04 != 0);
        if header & 0x02 == 0 {
            out.push((kind, data));
            break;
        }
        let (mut size, mut shift) = (0usize, 0);
        loop {
            let byte = *data.get(at).context("an OBU size runs past the packet")?;
            size |= usize::from(byte & 0x7f) << shift;
            at += 1;
            shift += 7;
            if byte & 0x80 == 0 || shift > 56 {
                break;
            }
        }
        let end = at.checked_add(size).filter(|&e| e <= data.len()).context("an OBU runs past the packet")?;
        out.push((kind, &data[..end]));
        data = &data[end..];
    }
    Ok(out)
}

/// OBU types (AV1 spec, 6.2.2).
const OBU_SEQUENCE_HEADER: u8 = 1;
const OBU_TEMPORAL_DELIMITER: u8 = 2;

impl Muxer {
    /// Create `temp` for `width` × `height` frames at `fps`; `av1c` is the encoder's 4-byte configuration header.
    pub fn create(temp: PathBuf, width: usize, height: usize, fps: f64, colour: Colour, av1c: [u8; 4]) -> Result<Self> {
        Ok(Self { file: Mp4File::create(temp, width, height, fps)?, colour, av1c, sequence_header: Vec::new() })
    }

    /// Append one temporal unit, without its temporal delimiter (the binding's rule).
    pub fn push(&mut self, unit: &[u8], key: bool) -> Result<()> {
        let mut parts = Vec::new();
        for (kind, obu) in obus(unit)? {
            if kind == OBU_TEMPORAL_DELIMITER {
                continue;
            }
            if kind == OBU_SEQUENCE_HEADER && self.sequence_header.is_empty() {
                self.sequence_header = obu.to_vec();
            }
            parts.push(obu);
        }
        self.file.push(&parts, key)
    }

    /// The track's sample entry: `av01` with the `av1C` of the encoder's header and the first sequence header.
    fn entry(&self) -> Codec {
        let (w, h) = self.file.size;
        let [_, profile_level, flags, _] = self.av1c;
        let bit = |k: u8| flags & (1 << k) != 0;
        let av1c = Av1c {
            seq_profile: profile_level >> 5,
            seq_level_idx_0: profile_level & 0x1f,
            seq_tier_0: bit(7),
            high_bitdepth: bit(6),
            twelve_bit: bit(5),
            monochrome: bit(4),
            chroma_subsampling_x: bit(3),
            chroma_subsampling_y: bit(2),
            chroma_sample_position: flags & 0x03,
            initial_presentation_delay: None,
            config_obus: self.sequence_header.clone(),
        };
        let c = self.colour;
        Codec::from(Av01 {
            visual: Visual { width: w, height: h, ..Default::default() },
            av1c,
            colr: Colr::new(c.primaries, c.transfer, c.matrix, c.full_range).ok(),
            ..Default::default()
        })
    }

    /// Write the index before the data and move the file to `target`.
    pub fn finish(self, target: &Path) -> Result<()> {
        let entry = self.entry();
        self.file.finish(target, entry, b"av01").context("the AV1 video")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obus_are_split_by_their_sizes() {
        // A temporal delimiter (type 2, size 0), then a padding OBU (type 15) of 3 bytes.
        let unit = [0x12, 0x00, 0x7a, 0x03, 1, 2, 3];
        let split = obus(&unit).unwrap();
        assert_eq!(split, [(2, &unit[..2]), (15, &unit[2..])]);
        assert!(obus(&[0x7a, 0x05, 1]).is_err(), "a size past the end");
    }
}
