//! The repair's dropout rule (`repair`, step 3) on real files: it finds none in any still of the test data (no real
//! scene holds a pixel four decades below every neighbour inside a source: the exact zeros of renders lie in the
//! dark), and fills the specks planted inside the brightest source of a real DWAB file as a lossy codec leaves them.

use eyeadapt_test_data as test_data;

use eyeadapt_model::colour::photopic;

#[test]
fn no_still_of_the_data_has_a_dropout() {
    for path in test_data::stills() {
        let Ok(image) = eyeadapt_io::read(&path, &Default::default()) else { continue };
        assert_eq!(image.info.sanitized.repaired.dropouts, 0, "{}", path.display());
    }
}

#[test]
fn specks_inside_a_dwab_files_brightest_source_are_filled_and_nothing_else_changes() {
    let path = test_data::data("stills/exr_codecs/office_comp_dwab_piz.exr");
    let image = eyeadapt_io::read(&path, &Default::default()).unwrap();
    let (w, h) = (image.frame.width(), image.frame.height());
    let mut pixels = image.frame.pixels().to_vec();
    // The brightest pixel whose eight neighbours are all within a decade of it: inside the source, not on its edge.
    let inside = |i: usize, p: &[[f32; 3]]| {
        let y = photopic(p[i]);
        [i - w - 1, i - w, i - w + 1, i - 1, i + 1, i + w - 1, i + w, i + w + 1]
            .iter()
            .all(|&j| photopic(p[j]) > 0.1 * y)
    };
    let centre = (1..h - 1)
        .flat_map(|y| (1..w - 1).map(move |x| y * w + x))
        .filter(|&i| inside(i, &pixels))
        .max_by(|&a, &b| photopic(pixels[a]).total_cmp(&photopic(pixels[b])))
        .unwrap();
    let before = pixels.clone();
    // A speck at 10⁻⁵ of the source: more than four decades below each neighbour (all within a decade of it).
    pixels[centre] = pixels[centre].map(|c| c * 1e-5);
    let repaired = eyeadapt_io::repair::repair(&mut pixels, w);
    assert_eq!(repaired.dropouts, 1, "the planted speck at {centre}");
    let y = photopic(pixels[centre]);
    assert!(y > 0.1 * photopic(before[centre]), "filled from its neighbours: {y} vs {}", photopic(before[centre]));
    let changed = pixels.iter().zip(&before).enumerate().filter(|(i, (p, q))| *i != centre && p != q).count();
    assert_eq!(changed, 0, "no other pixel of the file changes");
}
