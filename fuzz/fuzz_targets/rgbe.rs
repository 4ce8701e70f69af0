//! The Radiance RGBE decoder on arbitrary bytes: an error or a well-formed image, never a panic.

#![no_main]

use eyeadapt_io::{rgbe, Limits};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // 2^18 samples: large enough for every seed, small enough that a header cannot ask for gigabytes.
    let limits = Limits { max_samples: 1 << 18 };
    if let Ok(img) = rgbe::decode(data, &limits) {
        assert_eq!(img.pixels.len(), img.width * img.height);
        // (m + 0.5) 2^(e - 136) is finite and non-negative for every byte pair.
        assert!(img.pixels.iter().flatten().all(|v| v.is_finite() && *v >= 0.0));
    }
});
