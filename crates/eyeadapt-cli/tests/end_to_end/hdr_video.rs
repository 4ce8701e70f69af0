//! HDR video (`sequence` and `simulate --video` with `--hdr`): the embedded AV1 encoder's MP4 read back box by box,
//! the choice of encoder with and without ffmpeg, and, where ffprobe is on the PATH, what it reports of both
//! encoders' HDR10.

use crate::common;

use mp4_atom::{Codec, Colr, Decode, Ftyp, Moov, StszSamples};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn example() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/desk.exr")
}

/// A sequence of `n` copies of the example to `out`, with `extra`; `path` replaces the PATH when given.
fn sequence(n: usize, out: &Path, extra: &[&str], path: Option<&str>) -> Output {
    let ex = example();
    let mut args: Vec<&str> = vec!["sequence"];
    args.extend(std::iter::repeat_n(ex.to_str().unwrap(), n));
    args.extend(["-o", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    let mut command = Command::new(common::bin());
    command.args(&args);
    if let Some(p) = path {
        command.env("PATH", p);
    }
    command.output().unwrap()
}

/// The `ftyp` and `moov` of an MP4 file, which must come first, in that order.
fn index(path: &Path) -> (Ftyp, Moov) {
    let bytes = std::fs::read(path).unwrap();
    let mut cursor = std::io::Cursor::new(&bytes[..]);
    let ftyp = Ftyp::decode(&mut cursor).expect("ftyp first");
    let moov = Moov::decode(&mut cursor).expect("moov right after ftyp");
    (ftyp, moov)
}

/// What the one track of an AV1 MP4 says: (10-bit, 4:2:0, colr code points, samples, first sample is sync, the
/// av1C holds a sequence header OBU).
fn av1_track(path: &Path) -> (bool, bool, (u16, u16, u16, bool), usize, bool, bool) {
    let (_, moov) = index(path);
    assert_eq!(moov.trak.len(), 1, "one track");
    let stbl = &moov.trak[0].mdia.minf.stbl;
    let Codec::Av01(av01) = &stbl.stsd.codecs[0] else { panic!("an av01 sample entry: {:?}", stbl.stsd.codecs) };
    let c = &av01.av1c;
    let colr = match av01.colr.as_ref().expect("a colr box") {
        Colr::Nclx { colour_primaries, transfer_characteristics, matrix_coefficients, full_range_flag } => {
            (*colour_primaries, *transfer_characteristics, *matrix_coefficients, *full_range_flag)
        }
        other => panic!("colr nclx, not {other:?}"),
    };
    let samples = match &stbl.stsz.samples {
        StszSamples::Different { sizes } => sizes.len(),
        StszSamples::Identical { count, .. } => *count as usize,
    };
    let first_sync = stbl.stss.as_ref().is_some_and(|s| s.entries.first() == Some(&1));
    // OBU header of a sequence header: type 1 in bits 6-3.
    let sequence_header = c.config_obus.first().is_some_and(|b| (b >> 3) & 0x0f == 1);
    (
        c.high_bitdepth && !c.twelve_bit,
        c.chroma_subsampling_x && c.chroma_subsampling_y,
        colr,
        samples,
        first_sync,
        sequence_header,
    )
}

#[test]
fn embedded_hdr_video_is_10_bit_av1_in_mp4_tagged_bt2020_pq_or_hlg() {
    let dir = tempfile::tempdir().unwrap();
    for (transfer, code) in [("pq", 16), ("hlg", 18)] {
        let video = dir.path().join(format!("{transfer}.mp4"));
        let o = sequence(4, &video, &["--hdr", transfer, "--encoder", "embedded"], None);
        assert!(o.status.success(), "{transfer}: {}", common::stderr(&o));
        let (ten_bit, subsampled, colr, samples, first_sync, sequence_header) = av1_track(&video);
        assert!(ten_bit && subsampled, "{transfer}: 10-bit 4:2:0");
        assert_eq!(colr, (9, code, 9, false), "{transfer}: BT.2020, narrow range");
        assert_eq!(samples, 4, "{transfer}: one sample a frame");
        assert!(first_sync && sequence_header, "{transfer}: starts at a key frame, av1C has the sequence header");
    }
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "no temporary file left: {names:?}");
}

#[test]
fn without_ffmpeg_hdr_video_is_the_embedded_av1_by_default() {
    // No ffmpeg on this PATH, whatever the machine has: `auto` takes the embedded encoder.
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("v.mp4");
    let o = sequence(2, &video, &["--hdr", "pq"], Some(""));
    assert!(o.status.success(), "{}", common::stderr(&o));
    let (ten_bit, _, colr, samples, _, _) = av1_track(&video);
    assert!(ten_bit && colr == (9, 16, 9, false) && samples == 2, "{colr:?}");
    // What only ffmpeg writes is refused, naming it.
    let mkv = dir.path().join("v.mkv");
    let o = sequence(1, &mkv, &["--hdr", "pq"], Some(""));
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(".mkv") && err.contains("ffmpeg") && err.contains("10-bit HDR AV1 in .mp4"), "{err}");
    let o = sequence(1, &video, &["--hdr", "pq", "--depth", "8", "--overwrite"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(common::stderr(&o).contains("HDR video is 10-bit"), "{}", common::stderr(&o));
}

#[test]
fn simulate_writes_hdr_frames_and_an_hdr_time_lapse() {
    let dir = tempfile::tempdir().unwrap();
    let (frames, video) = (dir.path().join("frames"), dir.path().join("lapse.mp4"));
    let ex = example();
    let o = common::run(&[
        "simulate",
        "--before",
        "1000",
        "--scene",
        ex.to_str().unwrap(),
        "--at",
        "1s,1m",
        "-o",
        frames.to_str().unwrap(),
        "--video",
        video.to_str().unwrap(),
        "--encoder",
        "embedded",
        "--duration",
        "20s",
        "--speedup",
        "10",
        "--fps",
        "2",
        "--hdr",
        "hlg",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let (_, _, colr, samples, _, _) = av1_track(&video);
    assert_eq!((colr.1, samples), (18, 5), "HLG, 0 to 20 s in steps of 5 s");
    let frame = std::fs::read_dir(&frames).unwrap().next().unwrap().unwrap().path();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&frame).unwrap()));
    let info = decoder.read_info().unwrap().info().clone();
    assert_eq!(info.coding_independent_code_points.map(|c| c.transfer_function), Some(18), "HLG frames");
    assert_eq!(info.bit_depth, png::BitDepth::Sixteen);
}

/// The value of `key=NUM/DEN` (or `key=NUM`) in ffprobe's `default` output.
fn value(said: &str, key: &str) -> Option<f64> {
    let v = said.lines().find_map(|l| l.strip_prefix(&format!("{key}=")))?;
    match v.split_once('/') {
        Some((n, d)) => Some(n.parse::<f64>().ok()? / d.parse::<f64>().ok()?),
        None => v.parse().ok(),
    }
}

#[test]
fn ffprobe_reads_hdr10_from_the_embedded_and_the_ffmpeg_encoder() {
    if !Command::new("ffprobe").arg("-version").output().is_ok_and(|o| o.status.success()) {
        common::unavailable("HDR10 read back", "ffprobe (Debian's ffmpeg)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (encoder, codec) in [("embedded", "av1"), ("ffmpeg", "hevc")] {
        let video = dir.path().join(format!("{encoder}.mp4"));
        let o = sequence(3, &video, &["--hdr", "pq", "--encoder", encoder, "--display-peak", "800"], None);
        assert!(o.status.success(), "{encoder}: {}", common::stderr(&o));
        let probe = |entries: &[&str]| {
            let out = Command::new("ffprobe")
                .args(["-v", "error", "-select_streams", "v:0"])
                .args(entries)
                .arg(&video)
                .output()
                .unwrap();
            String::from_utf8_lossy(&out.stdout).into_owned()
        };
        let stream = probe(&[
            "-show_entries",
            "stream=codec_name,pix_fmt,color_transfer,color_primaries,color_space,nb_frames",
            "-of",
            "default=nw=1",
        ]);
        for expected in [
            format!("codec_name={codec}"),
            "pix_fmt=yuv420p10le".into(),
            "color_transfer=smpte2084".into(),
            "color_primaries=bt2020".into(),
            "color_space=bt2020nc".into(),
            "nb_frames=3".into(),
        ] {
            assert!(stream.contains(&expected), "{encoder}: {expected}: {stream}");
        }
        let frame = probe(&[
            "-show_frames",
            "-read_intervals",
            "%+#1",
            "-show_entries",
            "frame=side_data",
            "-of",
            "default=nw=1",
        ]);
        assert_eq!(value(&frame, "max_luminance"), Some(800.0), "{encoder}: the mastering display's peak: {frame}");
        assert!((value(&frame, "red_x").unwrap() - 0.708).abs() < 1e-3, "{encoder}: BT.2020 red: {frame}");
        assert_eq!(value(&frame, "max_content"), Some(800.0), "{encoder}: MaxCLL at the peak: {frame}");
    }
}

#[test]
fn a_frame_rate_rav1e_cannot_tile_is_an_error_naming_the_video_not_a_crash() {
    // rav1e asserts on the tiling that AV1's level limits need at a million frames a second.
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("fast.mp4");
    let o = sequence(1, &video, &["--hdr", "pq", "--encoder", "embedded", "--fps", "1000000"], None);
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(1), "an error, not a crash: {err}");
    assert!(err.contains("fast.mp4") && err.contains("cannot encode"), "{err}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "nothing left behind: {left:?}");
}

#[test]
fn ffmpeg_decodes_the_embedded_pq_video_to_the_pq_png_of_the_same_frame() {
    // One frame of the example through `sequence --hdr pq`, as an AV1 MP4 (the embedded encoder) and as a 16-bit PQ
    // PNG: the luma plane ffmpeg decodes from the video against the luma of the PNG's R'G'B' (BT.2020
    // non-constant luminance, 10-bit narrow range: 64 + 876 Y'). A wrong matrix or range in the encoder shifts the
    // codes by tens; the lossy AV1 coding scatters them by a few around no shift (measured: mean 0.03, median 3.6).
    // The luma plane, not ffmpeg's conversion back to R'G'B', whose own rounding moves every code by about -1.6.
    let dir = tempfile::tempdir().unwrap();
    let (video, png_pattern) = (dir.path().join("pq.mp4"), dir.path().join("f%02d.png"));
    let o = sequence(1, &video, &["--hdr", "pq", "--encoder", "embedded"], None);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let o = sequence(1, &png_pattern, &["--hdr", "pq"], None);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let Ok(out) = Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(&video)
        .args(["-frames:v", "1", "-f", "rawvideo", "-pix_fmt", "yuv420p10le", "-"])
        .output()
    else {
        common::unavailable("the HDR video decoded", "ffmpeg (Debian's)");
        return;
    };
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let frame = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "png"))
        .unwrap();
    let mut reader =
        png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&frame).unwrap())).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let signal = |c: &[u8]| f64::from(u16::from_be_bytes([c[0], c[1]])) / 65535.0;
    let luma: Vec<f64> = buf
        .chunks_exact(6)
        .map(|p| 64.0 + 876.0 * (0.2627 * signal(&p[0..2]) + 0.6780 * signal(&p[2..4]) + 0.0593 * signal(&p[4..6])))
        .collect();
    // The video's frame is padded to even sides: its luma plane is the first (w + w % 2) × (h + h % 2) codes.
    let (w, h) = (info.width as usize, info.height as usize);
    let video_w = w + w % 2;
    let decoded = |x: usize, y: usize| {
        f64::from(u16::from_le_bytes([out.stdout[2 * (y * video_w + x)], out.stdout[2 * (y * video_w + x) + 1]]))
    };
    let diff: Vec<f64> =
        (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| decoded(x, y) - luma[y * w + x]).collect();
    let shift = diff.iter().sum::<f64>() / diff.len() as f64;
    let mut abs: Vec<f64> = diff.iter().map(|s| s.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let median = abs[abs.len() / 2];
    assert!(shift.abs() <= 0.5, "the decoded luma is shifted by {shift:.2} codes on average");
    assert!(median <= 6.0, "median {median:.2} luma codes from the PNG's");
}
