//! Helpers shared by the GPU tests: the test data, the GPU, the CPU reference, 8-bit differences.

#![allow(dead_code, unused_imports)] // each test file uses its own part

use eyeadapt_gpu::{Gpu, GpuError};
use eyeadapt_model::Frame;

/// The data root: `../shared/data` beside the checkout, else the repository's corpus `testdata/`.
pub use eyeadapt_test_data::{corpus, distinct_stills, note, root, unavailable};

/// The GPU, opened once a test binary (its passes compile once: seconds on lavapipe), or `None` where no adapter
/// exists at all (said on stderr; in CI, which has Mesa's lavapipe, a failure); any other failure fails the test.
pub fn gpu() -> Option<Gpu> {
    static GPU: std::sync::OnceLock<Result<Gpu, String>> = std::sync::OnceLock::new();
    let opened = GPU.get_or_init(|| match Gpu::open() {
        Ok(g) => {
            note(&format!("GPU: {}", g.info().describe()));
            Ok(g)
        }
        Err(GpuError::NoAdapter) => Err(String::new()),
        Err(e) => Err(e.to_string()),
    });
    match opened {
        Ok(g) => Some(g.clone()),
        Err(e) if e.is_empty() => {
            unavailable("the GPU path", "a GPU adapter (or Mesa's lavapipe)");
            None
        }
        Err(e) => panic!("the GPU failed to open: {e}"),
    }
}

/// A still read and calibrated as `map` does by default (cd/m²).
pub fn scene(path: &std::path::Path) -> Frame {
    let image = eyeadapt_io::read(path, &Default::default()).unwrap();
    let cal = eyeadapt_model::calibration::resolve(Default::default(), image.info.calibration, &image.frame).unwrap();
    let mut frame = image.frame;
    eyeadapt_model::calibration::to_luminance(&mut frame, cal.scale);
    frame
}

/// The centre `width` x `height` of `frame`: real content at a fraction of the cost on a software GPU.
pub fn centre(frame: &Frame, width: usize, height: usize) -> Frame {
    let (x0, y0) = ((frame.width() - width) / 2, (frame.height() - height) / 2);
    let rows = frame.pixels().chunks(frame.width()).skip(y0).take(height);
    Frame::new(width, height, rows.flat_map(|row| row[x0..x0 + width].iter().copied()).collect()).unwrap()
}

/// The 99th percentile, the largest and the mean of the 8-bit differences of two code images.
pub fn steps(a: &[u8], b: &[u8]) -> (u8, u8, f64) {
    assert_eq!(a.len(), b.len());
    let mut diff: Vec<u8> = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).collect();
    let mean = diff.iter().map(|&d| f64::from(d)).sum::<f64>() / diff.len().max(1) as f64;
    diff.sort_unstable();
    (diff[(diff.len() - 1) * 99 / 100], diff[diff.len() - 1], mean)
}
