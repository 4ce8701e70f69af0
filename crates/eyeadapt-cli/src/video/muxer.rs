//! The embedded encoder's container: H.264 access units into an MP4 file (ISO/IEC 14496-12 and -15, `avc1` with
//! `avcC`) by the `mp4` crate. Samples stream to the file as they come, a second's worth buffered, with 4 bytes of
//! index per frame kept in memory; the index (`moov`) is written after the data and then moved before it
//! ([`faststart`]), so that a player can start while the file is still loading.

use super::h264::AccessUnit;
use anyhow::{bail, Context, Result};
use mp4::{AvcConfig, FourCC, MediaConfig, Mp4Box, Mp4Config, Mp4Sample, Mp4Writer, TrackConfig, TrackType, WriteBox};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom};

use std::path::{Path, PathBuf};

/// Ticks per frame: the time scale is `fps` × this, so that a frame rate given to three decimals is exact.
const TICKS_PER_FRAME: u32 = 1000;

/// An MP4 file being written under a temporary name.
pub struct Muxer {
    writer: Option<Mp4Writer<BufWriter<File>>>,
    temp: PathBuf,
    size: (u16, u16),
    timescale: u32,
    track: bool,
}

impl Muxer {
    /// Create `temp` for `width` × `height` frames at `fps`.
    pub fn create(temp: PathBuf, width: usize, height: usize, fps: f64) -> Result<Self> {
        let size = (u16::try_from(width)?, u16::try_from(height)?);
        let timescale = (fps * f64::from(TICKS_PER_FRAME)).round().clamp(1.0, f64::from(u32::MAX)) as u32;
        let file = File::create(&temp).with_context(|| format!("{}: cannot create", temp.display()))?;
        let config = Mp4Config {
            major_brand: FourCC::from(*b"isom"),
            minor_version: 512,
            compatible_brands: [b"isom", b"iso2", b"avc1", b"mp41"].into_iter().map(|b| FourCC::from(*b)).collect(),
            timescale,
        };
        let writer = Mp4Writer::write_start(BufWriter::new(file), &config)?;
        Ok(Self { writer: Some(writer), temp, size, timescale, track: false })
    }

    /// Append one frame.
    pub fn push(&mut self, unit: &AccessUnit<'_>) -> Result<()> {
        let writer = self.writer.as_mut().context("the video is closed")?;
        if !self.track {
            if !unit.key {
                bail!("the first frame is not an IDR frame");
            }
            writer.add_track(&TrackConfig {
                track_type: TrackType::Video,
                timescale: self.timescale,
                language: "und".into(),
                media_conf: MediaConfig::AvcConfig(AvcConfig {
                    width: self.size.0,
                    height: self.size.1,
                    seq_param_set: unit.sps.to_vec(),
                    pic_param_set: unit.pps.to_vec(),
                }),
            })?;
            self.track = true;
        }
        writer.write_sample(
            1,
            &Mp4Sample {
                start_time: 0,
                duration: TICKS_PER_FRAME,
                rendering_offset: 0,
                is_sync: unit.key,
                bytes: unit.sample.to_vec().into(),
            },
        )?;
        Ok(())
    }

    /// Write the index, put it before the data, and move the file to `target`.
    pub fn finish(mut self, target: &Path) -> Result<()> {
        let mut writer = self.writer.take().context("the video is closed")?;
        if !self.track {
            bail!("no frame to write");
        }
        writer.write_end()?;
        let file = writer.into_writer().into_inner().map_err(|e| e.into_error())?;
        drop(file);
        let moved = self.temp.with_extension("moov.mp4");
        let result = faststart(&self.temp, &moved).and_then(|()| {
            std::fs::rename(&moved, target).context("cannot move the video into place")?;
            Ok(())
        });
        let _ = std::fs::remove_file(&moved);
        result
    }
}

impl Drop for Muxer {
    /// The temporary file goes, whether the video was finished (then it was copied) or abandoned.
    fn drop(&mut self) {
        self.writer = None;
        let _ = std::fs::remove_file(&self.temp);
    }
}

/// The top-level boxes of an MP4 file: (type, offset, size).
fn boxes(file: &mut (impl Read + Seek), len: u64) -> Result<Vec<([u8; 4], u64, u64)>> {
    let mut found = Vec::new();
    let mut at = 0;
    while at < len {
        file.seek(SeekFrom::Start(at))?;
        let mut header = [0; 8];
        file.read_exact(&mut header)?;
        let kind = [header[4], header[5], header[6], header[7]];
        let size = match u32::from_be_bytes([header[0], header[1], header[2], header[3]]) {
            1 => {
                let mut large = [0; 8];
                file.read_exact(&mut large)?;
                u64::from_be_bytes(large)
            }
            0 => len - at,
            n => u64::from(n),
        };
        if size < 8 || at + size > len {
            bail!("a box overruns the file");
        }
        found.push((kind, at, size));
        at += size;
    }
    Ok(found)
}

/// Rewrite `from` (ftyp, mdat, moov) as `to` (ftyp, moov, mdat), the chunk offsets moved by the index's size.
fn faststart(from: &Path, to: &Path) -> Result<()> {
    let mut input = BufReader::new(File::open(from)?);
    let len = input.get_ref().metadata()?.len();
    let top = boxes(&mut input, len)?;
    let find = |kind: &[u8; 4]| top.iter().find(|b| &b.0 == kind).copied();
    let (Some(_), Some(mdat), Some(_)) = (find(b"ftyp"), find(b"mdat"), find(b"moov")) else {
        bail!("the file lacks ftyp, mdat or moov");
    };
    input.seek(SeekFrom::Start(0))?;
    let (ftyp_box, mut moov) = {
        let reader = mp4::Mp4Reader::read_header(&mut input, len)?;
        (reader.ftyp.clone(), reader.moov.clone())
    };
    // 64-bit offsets throughout: the moved ones may not fit in 32 bits.
    for trak in &mut moov.traks {
        let stbl = &mut trak.mdia.minf.stbl;
        if let Some(stco) = stbl.stco.take() {
            let co64 = stbl.co64.insert(Default::default());
            co64.entries = stco.entries.iter().map(|&o| u64::from(o)).collect();
        }
    }
    // The data moves from just after the ftyp to just after the ftyp and the index.
    let start = ftyp_box.box_size() + moov.box_size();
    let shift = start.checked_sub(mdat.1).context("the mdat is not after the ftyp")?;
    for trak in &mut moov.traks {
        for offset in trak.mdia.minf.stbl.co64.iter_mut().flat_map(|c| c.entries.iter_mut()) {
            *offset += shift;
        }
    }
    let mut out = BufWriter::new(File::create(to)?);
    ftyp_box.write_box(&mut out)?;
    moov.write_box(&mut out)?;
    if out.stream_position()? != start {
        bail!("the index came out at another size than measured");
    }
    input.seek(SeekFrom::Start(mdat.1))?;
    std::io::copy(&mut (&mut input).take(mdat.2), &mut out)?;
    let file = out.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::video::h264::H264;

    #[test]
    fn the_index_comes_first_and_points_at_every_sample() {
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
        assert!(!temp.exists() && !temp.with_extension("moov.mp4").exists(), "no temporary file left");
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
