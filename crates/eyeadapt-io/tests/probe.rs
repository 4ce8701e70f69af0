//! `probe_size` against `read`: on every file of the data root (stills, edge cases, sequences), the size from the
//! header alone is the size of the frame `read` gives, for both OpenEXR windows and each part; a file whose header
//! does not read does not read at all.

use eyeadapt_test_data as test_data;

use eyeadapt_io::{probe_size, read, Crop, ReadOptions};

#[test]
fn the_header_gives_the_size_read_gives_on_every_file() {
    let root = &test_data::root().dir;
    let (mut compared, mut refused) = (0, 0);
    for path in ["stills", "edge", "sequences"].iter().flat_map(|d| test_data::all_files(&root.join(d))) {
        let parts = read(&path, &ReadOptions::default()).map(|i| i.info.parts).unwrap_or_default();
        let mut selections: Vec<ReadOptions> = vec![ReadOptions::default()];
        if path.extension().is_some_and(|e| e == "exr") {
            selections.push(ReadOptions { crop: Crop::Data, ..Default::default() });
            selections.extend(
                parts
                    .iter()
                    .filter(|p| !p.is_empty())
                    .map(|p| ReadOptions { part: Some(p.clone()), ..Default::default() }),
            );
        }
        for options in selections {
            let name = format!("{} ({:?} {:?})", path.display(), options.part, options.crop);
            match (read(&path, &options), probe_size(&path, &options)) {
                (Ok(image), Ok(size)) => {
                    assert_eq!(size, (image.frame.width(), image.frame.height()), "{name}");
                    compared += 1;
                }
                (Ok(_), Err(e)) => panic!("{name}: reads, but its header does not: {e}"),
                (Err(_), Ok(_)) => {} // a good header before damaged or unsupported pixels
                (Err(_), Err(e)) => {
                    assert!(e.to_string().starts_with(&path.display().to_string()), "the error names the file: {e}");
                    refused += 1;
                }
            }
        }
    }
    test_data::note(&format!("probe_size: {compared} sizes compared, {refused} headers refused"));
    assert!(compared > 20, "only {compared} files compared");
}
