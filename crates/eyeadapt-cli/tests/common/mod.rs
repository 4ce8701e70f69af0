//! Helpers shared by the integration tests: the shared data folder, downsampling, 8-bit encoding.

#![allow(dead_code)]

use eyeadapt_model::Frame;
use std::path::PathBuf;
use std::process::{Command, Output};

/// `../shared/data` beside the checkout (CI has it there too).
pub fn data_dir() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../..");
    let d = root.join("shared/data");
    assert!(d.is_dir(), "the shared data folder is missing: {}", d.display());
    d
}

/// Every file of `stills/`, sorted.
pub fn stills() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = ["exr", "exr_codecs", "rgbe"]
        .iter()
        .flat_map(|d| std::fs::read_dir(data_dir().join("stills").join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// The first `n` stills, as strings for a command line.
pub fn readable_stills(n: usize) -> Vec<String> {
    stills().into_iter().take(n).map(|p| p.display().to_string()).collect()
}

/// Box-downsample by an integer factor.
pub fn downsample(frame: &Frame, f: usize) -> Frame {
    let (w, h) = (frame.width() / f, frame.height() / f);
    let mut out = vec![[0.0f32; 3]; w * h];
    for (i, o) in out.iter_mut().enumerate() {
        let (x, y) = (i % w, i / w);
        for dy in 0..f {
            for dx in 0..f {
                let p = frame.pixels()[(y * f + dy) * frame.width() + x * f + dx];
                (0..3).for_each(|c| o[c] += p[c] / (f * f) as f32);
            }
        }
    }
    Frame::new(w, h, out).unwrap()
}

/// Path of the built `eyeadapt` binary.
pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_eyeadapt"))
}

/// Run the binary with `args`.
pub fn run(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().expect("the binary runs")
}

/// What the binary wrote on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
