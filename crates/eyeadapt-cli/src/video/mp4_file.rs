//! The embedded encoders' container: one video track in an MP4 file (ISO/IEC 14496-12), its boxes encoded by the
//! `mp4-atom` crate; the track's sample entry comes from the codec's layer (`avc1` with `avcC` for H.264,
//! [`super::h264mp4`]; `av01` with `av1C` and an `nclx` `colr` for AV1, [`super::av1mp4`]). Samples stream to a data
//! file as they come, with 12 bytes of index per frame kept in memory; at the end the file is laid out `ftyp`,
//! `moov`, `mdat`, so that a player can start while it loads.

use anyhow::{bail, Context, Result};
use mp4_atom::{
    Co64, Codec, Dinf, Dref, Encode, Ftyp, Hdlr, Mdhd, Mdia, Minf, Moov, Mvhd, Stbl, Stsc, StscEntry, Stsd, Stss, Stsz,
    StszSamples, Stts, SttsEntry, Tkhd, Trak, Url, Vmhd,
};
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// Ticks per frame: the time scale is `fps` × this, so that a frame rate given to three decimals is exact.
const TICKS_PER_FRAME: u32 = 1000;

/// An MP4 file being written under a temporary name.
pub struct Mp4File {
    data: Option<BufWriter<File>>,
    data_path: PathBuf,
    temp: PathBuf,
    /// The frame's width and height.
    pub size: (u16, u16),
    timescale: u32,
    sizes: Vec<u32>,
    keys: Vec<u32>,
}

impl Mp4File {
    /// Create `temp` (and its data file beside it) for `width` × `height` frames at `fps`.
    pub fn create(temp: PathBuf, width: usize, height: usize, fps: f64) -> Result<Self> {
        let size = (u16::try_from(width)?, u16::try_from(height)?);
        let timescale = (fps * f64::from(TICKS_PER_FRAME)).round().clamp(1.0, f64::from(u32::MAX)) as u32;
        let data_path = temp.with_extension("mdat");
        let file = File::create(&data_path).with_context(|| format!("{}: cannot create", data_path.display()))?;
        Ok(Self {
            data: Some(BufWriter::new(file)),
            data_path,
            temp,
            size,
            timescale,
            sizes: Vec::new(),
            keys: Vec::new(),
        })
    }

    /// Append one frame, written as its `parts` one after the other; `key`: decoding can start here.
    pub fn push(&mut self, parts: &[&[u8]], key: bool) -> Result<()> {
        let data = self.data.as_mut().context("the video is closed")?;
        if self.sizes.is_empty() && !key {
            bail!("the first frame is not a key frame");
        }
        let mut size = 0;
        for part in parts {
            data.write_all(part)?;
            size += part.len();
        }
        self.sizes.push(u32::try_from(size)?);
        if key {
            self.keys.push(self.sizes.len() as u32);
        }
        Ok(())
    }

    /// The index of the samples, their chunk offsets counted from `data_start`.
    fn moov(&self, entry: &Codec, data_start: u64) -> Moov {
        let frames = self.sizes.len() as u64;
        let duration = frames * u64::from(TICKS_PER_FRAME);
        let (w, h) = self.size;
        let mut offsets = Vec::with_capacity(self.sizes.len());
        let mut at = data_start;
        for &s in &self.sizes {
            offsets.push(at);
            at += u64::from(s);
        }
        let stbl = Stbl {
            stsd: Stsd { codecs: vec![entry.clone()] },
            stts: Stts { entries: vec![SttsEntry { sample_count: frames as u32, sample_delta: TICKS_PER_FRAME }] },
            stss: Some(Stss { entries: self.keys.clone() }),
            stsc: Stsc {
                entries: vec![StscEntry { first_chunk: 1, samples_per_chunk: 1, sample_description_index: 1 }],
            },
            stsz: Stsz { samples: StszSamples::Different { sizes: self.sizes.clone() } },
            co64: Some(Co64 { entries: offsets }),
            ..Default::default()
        };
        Moov {
            mvhd: Mvhd { timescale: self.timescale, duration, next_track_id: 2, ..Default::default() },
            trak: vec![Trak {
                tkhd: Tkhd {
                    track_id: 1,
                    duration,
                    enabled: true,
                    in_movie: true,
                    width: w.into(),
                    height: h.into(),
                    ..Default::default()
                },
                mdia: Mdia {
                    mdhd: Mdhd { timescale: self.timescale, duration, language: "und".into(), ..Default::default() },
                    hdlr: Hdlr { handler: b"vide".into(), name: "eyeadapt".into() },
                    minf: Minf {
                        vmhd: Some(Vmhd::default()),
                        dinf: Dinf { dref: Dref { entries: vec![Url { location: String::new() }.into()] } },
                        stbl,
                        ..Default::default()
                    },
                },
                ..Default::default()
            }],
            ..Default::default()
        }
    }

    /// Write the index (the track's sample `entry`; `brand`, the codec's compatible brand) before the data and move
    /// the file to `target`.
    pub fn finish(mut self, target: &Path, entry: Codec, brand: &[u8; 4]) -> Result<()> {
        let data = self.data.take().context("the video is closed")?;
        if self.sizes.is_empty() {
            bail!("no frame to write");
        }
        data.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        let ftyp = Ftyp {
            major_brand: b"isom".into(),
            minor_version: 512,
            compatible_brands: vec![b"isom".into(), b"iso6".into(), (*brand).into(), b"mp41".into()],
        };
        let mut head = Vec::new();
        ftyp.encode(&mut head)?;
        // The index's size does not depend on the offsets it holds (64-bit each): measure it, then fill them in.
        let moov_len = {
            let mut probe = Vec::new();
            self.moov(&entry, 0).encode(&mut probe)?;
            probe.len() as u64
        };
        let payload: u64 = self.sizes.iter().map(|&s| u64::from(s)).sum();
        let data_start = head.len() as u64 + moov_len + 16;
        self.moov(&entry, data_start).encode(&mut head)?;
        if head.len() as u64 != data_start - 16 {
            bail!("the index came out at another size than measured");
        }
        // A 64-bit mdat header: size 1, the type, the large size.
        head.extend_from_slice(&1u32.to_be_bytes());
        head.extend_from_slice(b"mdat");
        head.extend_from_slice(&(payload + 16).to_be_bytes());
        let mut out = BufWriter::new(File::create(&self.temp).with_context(|| format!("{}", self.temp.display()))?);
        out.write_all(&head)?;
        std::io::copy(&mut File::open(&self.data_path)?, &mut out)?;
        if out.stream_position()? != data_start + payload {
            bail!("the data came out at another size than indexed");
        }
        out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&self.temp, target).context("cannot move the video into place")
    }
}

impl Drop for Mp4File {
    /// The temporary files go, whether the video was finished (then the data was copied) or abandoned.
    fn drop(&mut self) {
        self.data = None;
        let _ = std::fs::remove_file(&self.data_path);
        let _ = std::fs::remove_file(&self.temp);
    }
}
