//! Readers on the unusual files of `../shared/data/edge`: orientations, PFM variants, windows, multi-part.

mod common;

use eyeadapt_io::{read, Crop, ReadOptions};
use std::path::PathBuf;

fn edge(p: &str) -> PathBuf {
    common::data_dir().join("edge").join(p)
}

#[test]
fn rgbe_orientations_follow_radiance() {
    // KDE's test set stores one picture in all eight resolution strings. The four row-major ones must decode to the
    // same pixels. For the column-major ones Radiance's pix2loc (ray/src/common/resolu.c) puts position 0 of a
    // "+Y" scanline at the bottom; KDE's files were written with it at the top, so under Radiance's rule they decode
    // to the same picture upside down, and all four agree with each other.
    let load = |k: usize| read(&edge(&format!("rgbe/kde_orientation{k}.hdr")), &ReadOptions::default()).unwrap().frame;
    let reference = load(1);
    for k in 2..=4 {
        assert_eq!(load(k), reference, "orientation {k}");
    }
    let (w, h) = (reference.width(), reference.height());
    let flipped: Vec<[f32; 3]> = (0..w * h).map(|i| reference.pixels()[(h - 1 - i / w) * w + i % w]).collect();
    for k in 5..=8 {
        let f = load(k);
        assert_eq!((f.width(), f.height()), (w, h), "orientation {k}");
        assert_eq!(f.pixels(), flipped.as_slice(), "orientation {k}");
    }
}

#[test]
fn pfm_variants_agree() {
    let load = |p: &str| read(&edge(&format!("pfm/{p}")), &ReadOptions::default()).unwrap();
    let rgb = load("kde_testcard_rgb.pfm");
    let half = load("kde_testcard_rgb_half.phm");
    assert!(half.info.format.contains("half"));
    let worst = rgb
        .frame
        .pixels()
        .iter()
        .flatten()
        .zip(half.frame.pixels().iter().flatten())
        .map(|(a, b)| (a - b).abs() / a.abs().max(1e-3))
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-2, "half-float copy within 1% (a layout or byte-order bug gives O(1)): {worst}");
    let grey = load("kde_testcard_gray.pfm");
    assert!(grey.info.format.contains("grey") && grey.frame.pixels().iter().all(|p| p[0] == p[1] && p[1] == p[2]));
    let little = load("oiio_test-2.pfm");
    let big = load("oiio_test-3.pfm");
    assert!(little.info.format.contains("little") && big.info.format.contains("big"));
    assert_eq!(load("kde_comment_gray_half.phm").frame.width(), 256);
}

#[test]
fn exr_data_window_inside_the_display_window() {
    // t08: data window (30, 40) 400x300 inside a 501x401 display window.
    let path = edge("exr_displaywindow/t08.exr");
    let display = read(&path, &ReadOptions::default()).unwrap();
    let data = read(&path, &ReadOptions { crop: Crop::Data, ..Default::default() }).unwrap();
    assert_eq!((display.frame.width(), display.frame.height()), (501, 401));
    assert_eq!((data.frame.width(), data.frame.height()), (400, 300));
    let at = |f: &eyeadapt_model::Frame, x: usize, y: usize| f.pixels()[y * f.width() + x];
    assert_eq!(at(&display.frame, 5, 5), [0.0; 3], "outside the data window is black");
    assert_eq!(at(&display.frame, 30 + 17, 40 + 23), at(&data.frame, 17, 23));
}

#[test]
fn exr_multipart_lists_parts_and_selects_by_name() {
    let path = edge("exr_multipart_sequence/multipart.0001.exr");
    let first = read(&path, &ReadOptions::default()).unwrap();
    assert_eq!(first.info.parts.len(), 10);
    assert_eq!(first.info.part, Some(0));
    let left = read(&path, &ReadOptions { part: Some("rgba_left".into()), ..Default::default() }).unwrap();
    assert_eq!(left.info.parts[left.info.part.unwrap()], "rgba_left");
    assert_ne!(left.frame, first.frame, "the two views differ");
    let err = read(&path, &ReadOptions { part: Some("nope".into()), ..Default::default() }).unwrap_err();
    assert!(err.to_string().contains("no part named 'nope'"), "{err}");
}
