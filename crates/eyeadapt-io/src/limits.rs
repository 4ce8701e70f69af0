//! Limits checked against a header before anything is allocated.

use crate::error::FileErrorKind;

/// Default largest image: 10^9 samples (width × height × channels), about 4 GB of f32.
pub const DEFAULT_MAX_SAMPLES: u64 = 1_000_000_000;

/// Size limits for decoding.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Largest width × height × channels accepted.
    pub max_samples: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self { max_samples: DEFAULT_MAX_SAMPLES }
    }
}

impl Limits {
    /// Fail if a `width` × `height` image of `channels` is over the limit.
    pub fn check(&self, width: usize, height: usize, channels: usize) -> Result<(), FileErrorKind> {
        let samples = (width as u64).saturating_mul(height as u64).saturating_mul(channels as u64);
        if samples > self.max_samples {
            return Err(FileErrorKind::TooLarge(format!(
                "{width}x{height}x{channels} = {samples} samples, over the limit of {}",
                self.max_samples
            )));
        }
        Ok(())
    }
}

/// `n` black pixels, or an error if the memory cannot be had (allocation failure is an error, not an abort). The
/// zeros are written by all threads: the first write to fresh memory faults its pages in, which one thread alone
/// would do slowly for a large frame.
pub(crate) fn black_pixels(n: usize) -> Result<Vec<[f32; 3]>, FileErrorKind> {
    use rayon::prelude::*;
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| FileErrorKind::TooLarge(format!("cannot allocate {n} pixels")))?;
    v.par_extend(rayon::iter::repeat_n([0.0; 3], n));
    Ok(v)
}
