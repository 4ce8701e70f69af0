//! Helpers shared by the integration tests: the test data, downsampling, 8-bit encoding.

use eyeadapt_model::Frame;
use std::path::PathBuf;
use std::process::{Command, Output};

/// The data root: `../shared/data` beside the checkout, else the repository's corpus `testdata/`.
pub use eyeadapt_test_data::{all_files, corpus, data, distinct_stills, files, full, root, stills, unavailable};

/// The data root's folder.
pub fn data_dir() -> PathBuf {
    root().dir.clone()
}

/// `n` inputs for a batch that takes a while: the root's eight largest stills, copied into `dir` under names of their
/// own as often as it takes, as strings for a command line.
pub fn batch(n: usize, dir: &std::path::Path) -> Vec<String> {
    let mut stills = stills();
    stills.sort_by_key(|p| std::cmp::Reverse(std::fs::metadata(p).unwrap().len()));
    stills.truncate(n.min(8));
    (0..n)
        .map(|i| {
            let src = &stills[i % stills.len()];
            let copy = dir.join(format!("{i:02}_{}", src.file_name().unwrap().to_string_lossy()));
            std::fs::copy(src, &copy).unwrap();
            copy.display().to_string()
        })
        .collect()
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

/// An 8-bit sRGB code (0-255, or a mean of codes) as a linear value in [0, 1] (IEC 61966-2-1).
pub fn srgb_linear(code: f64) -> f64 {
    let v = code / 255.0;
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}
