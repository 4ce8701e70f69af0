//! `eyeadapt_io::read` on arbitrary bytes in a file: the sniffing, the four readers (OpenEXR: the `exr` crate's
//! blocks and our own PIZ decoder, luminance/chroma scan-line reader, B44 decoder and chroma reconstruction; TIFF:
//! our tag checks and the `tiff` crate's decoder; JPEG XL: jxl-oxide and our colour-encoding checks), the sanitizing and the conversion to the working space. The first byte chooses the options: bit 0 the data window
//! (`--crop data`), bit 1 a second read of one part by name, bit 2 a third of one view by name (bits 3-7 pick
//! which).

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
    let options = ReadOptions { crop, limits: Limits { max_samples: 1 << 18 }, ..Default::default() };
    let first = eyeadapt_io::read(tmp.path(), &options);
    check(tmp.path(), &first);
    // One of the names the file has (or one it has not).
    let pick = |names: Vec<String>, none: &str| match names.len() {
        0 => none.to_string(),
        n => names[usize::from(flags >> 3) % n].clone(),
    };
    if flags & 2 != 0 {
        let part = pick(first.as_ref().map(|i| i.info.parts.clone()).unwrap_or_default(), "no such part");
        check(tmp.path(), &eyeadapt_io::read(tmp.path(), &ReadOptions { part: Some(part), ..options.clone() }));
    }
    if flags & 4 != 0 {
        let view = pick(first.as_ref().map(|i| i.info.views.clone()).unwrap_or_default(), "no such view");
        check(tmp.path(), &eyeadapt_io::read(tmp.path(), &ReadOptions { view: Some(view), ..options.clone() }));
    }
});
