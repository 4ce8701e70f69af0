//! `eyeadapt_io::read` on arbitrary bytes in a file: the sniffing, the three readers (OpenEXR through `exr`), the
//! sanitizing and the conversion to the working space. The first byte chooses the options: bit 0 the data window
//! (`--crop data`), bit 1 a second read of one part by name (bits 2-7 pick which).

#![no_main]

use eyeadapt_io::{Crop, Limits, ReadOptions};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fn check(path: &Path, result: &eyeadapt_io::Result<eyeadapt_io::HdrImage>) {
    match result {
        Ok(img) => {
            let f = &img.frame;
            assert_eq!(f.pixels().len(), f.width() * f.height());
            assert!(f.pixels().iter().flatten().all(|v| v.is_finite()), "a sample is not finite after sanitizing");
        }
        Err(e) => assert_eq!(e.path, path, "every error names the file"),
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&flags, file)) = data.split_first() else { return };
    let tmp = tempfile::NamedTempFile::new().expect("temporary file");
    std::fs::write(tmp.path(), file).expect("write the input");
    let crop = if flags & 1 == 1 { Crop::Data } else { Crop::Display };
    let mut options = ReadOptions { part: None, crop, limits: Limits { max_samples: 1 << 18 } };
    let first = eyeadapt_io::read(tmp.path(), &options);
    check(tmp.path(), &first);
    if flags & 2 != 0 {
        let parts = first.as_ref().map(|i| i.info.parts.clone()).unwrap_or_default();
        options.part = Some(match parts.len() {
            0 => "no such part".into(),
            n => parts[usize::from(flags >> 2) % n].clone(),
        });
        check(tmp.path(), &eyeadapt_io::read(tmp.path(), &options));
    }
});
