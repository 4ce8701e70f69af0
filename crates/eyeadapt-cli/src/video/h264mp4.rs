//! H.264 access units as the track of an MP4 file ([`super::mp4_file`]): `avc1` with `avcC` (ISO/IEC 14496-15),
//! the parameter sets out of band, each sample its NAL units after their 4-byte lengths.

use super::h264::AccessUnit;
use super::mp4_file::Mp4File;
use anyhow::{Context, Result};
use mp4_atom::{Avc1, Avcc, Codec, Visual};
use std::path::{Path, PathBuf};

/// An H.264 MP4 being written under a temporary name.
pub struct Muxer {
    file: Mp4File,
    /// The sequence and picture parameter sets, from the first frame.
    sets: Option<(Vec<u8>, Vec<u8>)>,
}

impl Muxer {
    /// Create `temp` for `width` × `height` frames at `fps`.
    pub fn create(temp: PathBuf, width: usize, height: usize, fps: f64) -> Result<Self> {
        Ok(Self { file: Mp4File::create(temp, width, height, fps)?, sets: None })
    }

    /// Append one frame.
    pub fn push(&mut self, unit: &AccessUnit<'_>) -> Result<()> {
        self.file.push(&[unit.sample], unit.key)?;
        self.sets.get_or_insert_with(|| (unit.sps.to_vec(), unit.pps.to_vec()));
        Ok(())
    }

    /// Write the index before the data and move the file to `target`.
    pub fn finish(self, target: &Path) -> Result<()> {
        let Muxer { file, sets } = self;
        let (sps, pps) = sets.context("no frame to write")?;
        let (w, h) = file.size;
        let avcc = Avcc::new(&sps, &pps).context("the encoder's parameter sets")?;
        let entry = Codec::from(Avc1 {
            visual: Visual { width: w, height: h, ..Default::default() },
            avcc,
            ..Default::default()
        });
        file.finish(target, entry, b"avc1").context("the H.264 video")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::video::h264::H264;

    #[test]
    fn the_index_comes_first_and_points_at_every_sample() {
        // Read back by the `mp4` crate, a parser independent of the writer's `mp4-atom`.
        let dir = tempfile::tempdir().unwrap();
        let (temp, target) = (dir.path().join(".eyeadapt-test.mp4"), dir.path().join("v.mp4"));
        let (w, h) = (48, 32);
        let mut encoder = H264::new(w, h, 25.0).unwrap();
        let mut muxer = Muxer::create(temp.clone(), w, h, 25.0).unwrap();
        let mut samples = Vec::new();
        for k in 0..30u8 {
            let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i as u8).wrapping_mul(k)).collect();
            let unit = encoder.encode(&rgb).unwrap();
            samples.push(unit.sample.to_vec());
            muxer.push(&unit).unwrap();
        }
        muxer.finish(&target).unwrap();
        assert!(!temp.exists() && !temp.with_extension("mdat").exists(), "no temporary file left");
        let bytes = std::fs::read(&target).unwrap();
        let kinds: Vec<&[u8]> = [4, 4 + u32::from_be_bytes(bytes[..4].try_into().unwrap()) as usize]
            .iter()
            .map(|&at| &bytes[at..at + 4])
            .collect();
        assert_eq!(kinds, [b"ftyp", b"moov"], "moov right after ftyp");
        let mut reader = mp4::Mp4Reader::read_header(std::io::Cursor::new(&bytes), bytes.len() as u64).unwrap();
        let track = &reader.tracks()[&1];
        assert_eq!((track.width(), track.height(), track.sample_count()), (48, 32, 30));
        assert_eq!(track.frame_rate(), 25.0);
        for (i, expected) in samples.iter().enumerate() {
            let sample = reader.read_sample(1, i as u32 + 1).unwrap().unwrap();
            assert_eq!(&sample.bytes[..], &expected[..], "sample {i}");
            assert!(sample.is_sync || i > 0, "decoding starts at an IDR frame");
        }
    }
}
