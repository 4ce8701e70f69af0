//! The PFM / PHM decoder on arbitrary bytes: an error or a well-formed image, never a panic.

#![no_main]

use eyeadapt_io::{pfm, Limits};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = Limits { max_samples: 1 << 18 };
    if let Ok(img) = pfm::decode(data, &limits) {
        assert_eq!(img.pixels.len(), img.width * img.height);
        if img.grey {
            assert!(img.pixels.iter().all(|p| p[0].to_bits() == p[1].to_bits() && p[1].to_bits() == p[2].to_bits()));
        }
    }
});
