//! `--device`: the GPU path through the command line against the CPU path (8-bit PNG, at most a step at the 99th
//! percentile and two at most), its refusals, and `info --devices`. The GPU tests need an adapter; CI has Mesa's
//! lavapipe. Without any, they say so and are not run.

use crate::common;

use std::path::Path;

/// Whether an adapter exists; if not, says so for the calling test.
fn have_gpu(what: &str) -> bool {
    let found = !eyeadapt_gpu::adapters().is_empty();
    if !found {
        common::unavailable(what, "a GPU adapter (or Mesa's lavapipe)");
    }
    found
}

/// An 8-bit RGB PNG's samples.
fn png_rgb(path: &Path) -> Vec<u8> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    assert_eq!(info.color_type.samples(), 3, "{}: RGB", path.display());
    buf
}

/// The 99th percentile and the largest difference of two code images, in 8-bit steps.
fn steps(a: &[u8], b: &[u8]) -> (u8, u8) {
    assert_eq!(a.len(), b.len());
    let mut d: Vec<u8> = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).collect();
    d.sort_unstable();
    (d[(d.len() - 1) * 99 / 100], d[d.len() - 1])
}

fn ok(args: &[&str]) -> String {
    let o = common::run(args);
    assert!(o.status.success(), "{args:?}: {}", common::stderr(&o));
    common::stderr(&o)
}

#[test]
fn map_on_the_gpu_is_within_one_8bit_step_of_the_cpu() {
    if !have_gpu("map --device gpu") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // At night with the rods' share drawn blue; in daylight anchored to the display's white.
    let night: &[&str] = &["--scene-luminance", "0.05", "--blue-shift"];
    let daylight: &[&str] = &["--scene-luminance", "5000", "--display", "anchored"];
    for (name, extra) in [
        ("stills/exr/Garden.exr", &[][..]),
        ("stills/rgbe/imagers_image1_128x85.hdr", &[]),
        ("stills/exr/Garden.exr", night),
        ("stills/exr/Garden.exr", daylight),
    ] {
        let input = common::data(name);
        let (gpu, cpu) = (dir.path().join("gpu.png"), dir.path().join("cpu.png"));
        let (i, g, c) = (input.to_str().unwrap(), gpu.to_str().unwrap(), cpu.to_str().unwrap());
        let said = ok(&[&["map", i, "-o", g, "--device", "gpu", "-v", "--overwrite"][..], extra].concat());
        assert!(said.contains("device: GPU "), "-v names the adapter: {said}");
        ok(&[&["map", i, "-o", c, "--device", "cpu", "--overwrite"][..], extra].concat());
        let (p99, max) = steps(&png_rgb(&gpu), &png_rgb(&cpu));
        println!("{name} {extra:?}: p99 {p99} max {max}");
        assert!(p99 <= 1 && max <= 2, "{name} {extra:?}: p99 {p99} max {max} steps");
    }
    // The blue shift is drawn on the GPU, not dropped: the night picture without it differs.
    let (shifted, grey) = (dir.path().join("gpu.png"), dir.path().join("grey.png"));
    let input = common::data("stills/exr/Garden.exr");
    ok(&["map", input.to_str().unwrap(), "-o", grey.to_str().unwrap(), "--device", "gpu", "--scene-luminance", "0.05"]);
    let (_, max) = steps(&png_rgb(&shifted), &png_rgb(&grey));
    assert!(max > 10, "--blue-shift changes the night picture on the GPU (max {max} steps)");
}

#[test]
fn a_sequence_on_the_gpu_is_within_one_8bit_step_of_the_cpu() {
    if !have_gpu("sequence --device gpu") {
        return;
    }
    let src = common::corpus().join("sequences/beachball_small");
    let dir = tempfile::tempdir().unwrap();
    for device in ["gpu", "cpu"] {
        let out = dir.path().join(format!("{device}.%02d.png"));
        let args = ["sequence", src.to_str().unwrap(), "-o", out.to_str().unwrap(), "--start-adapted-to", "0.01"];
        let said = ok(&[&args[..], &["--fps", "2", "--time-course", "fitted", "--device", device, "-v"]].concat());
        assert!(said.contains(&format!("device: {}", device.to_uppercase())), "{device}: {said}");
    }
    for i in 1..=4 {
        let frame = |device: &str| png_rgb(&dir.path().join(format!("{device}.{i:02}.png")));
        let (p99, max) = steps(&frame("gpu"), &frame("cpu"));
        println!("frame {i}: p99 {p99} max {max}");
        assert!(p99 <= 1 && max <= 2, "frame {i}: p99 {p99} max {max} steps");
    }
}

#[test]
fn the_gpu_refuses_what_it_does_not_do_before_anything_is_written() {
    let input = common::data("stills/exr/Garden.exr");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png");
    let (i, o) = (input.to_str().unwrap(), out.to_str().unwrap());
    let maps = dir.path().join("maps.exr");
    for (extra, says) in [
        (&["--filter", "exact"][..], "--filter exact"),
        (&["--acuity"][..], "--acuity"),
        (&["--glare"][..], "--glare"),
        (&["--human"][..], "--acuity"),
        (&["--sigma-g", "20"][..], "--sigma-g"),
        (&["--save-adaptation", maps.to_str().unwrap()][..], "--save-adaptation"),
    ] {
        let o = common::run(&[&["map", i, "-o", o, "--device", "gpu"][..], extra].concat());
        let err = common::stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains("--device gpu") && err.contains(says), "{extra:?}: {err}");
        assert!(!out.exists() && !maps.exists(), "{extra:?}: nothing written");
    }
    // --device auto takes the CPU for them, silently.
    for extra in ["--acuity", "--glare", "--blue-shift"] {
        let o = common::run(&["map", i, "-o", o, extra, "--overwrite"]);
        assert!(o.status.success() && out.exists(), "{extra}: {}", common::stderr(&o));
    }
}

#[test]
fn info_lists_the_devices() {
    let o = common::run(&["info", "--devices"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let listed = text.lines().filter(|l| l.trim_start().starts_with("1. ")).count();
    assert_eq!(listed, usize::from(!eyeadapt_gpu::adapters().is_empty()), "{text}");
    assert!(text.contains("GPU adapter"), "{text}");
}
