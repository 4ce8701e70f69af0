//! The `eyeadapt` binary end to end, on the real files of the test data (`common::root`) and the bundled example.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{run, stderr};

fn example() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/desk.exr")
}

/// 8-bit RGB of a PNG/JPEG/TIFF written by the tool.
fn rgb8(path: &Path) -> image::RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8()
}

fn saturation(img: &image::RgbImage) -> f64 {
    let s: f64 = img
        .pixels()
        .map(|p| {
            let (mx, mn) = (p.0.iter().max().copied().unwrap(), p.0.iter().min().copied().unwrap());
            if mx == 0 {
                0.0
            } else {
                f64::from(mx - mn) / f64::from(mx)
            }
        })
        .sum();
    s / f64::from(img.width() * img.height())
}

#[test]
fn maps_every_still_of_the_data() {
    let out = tempfile::tempdir().unwrap();
    let stills = common::stills();
    let mut args = vec!["map".to_string(), "--out-dir".into(), out.path().display().to_string()];
    args.extend(stills.iter().map(|p| p.display().to_string()));
    let o = Command::new(common::bin()).args(&args).output().unwrap();
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(o.status.code(), Some(0), "every still reads, luminance/chroma ones included: {err}");
    assert_eq!(err.lines().count(), 0, "{err}");
    for still in &stills {
        let name = still.file_name().unwrap().to_string_lossy().to_string();
        let stem = still.file_stem().unwrap().to_string_lossy().to_string();
        let shared = stills.iter().filter(|p| p.file_stem() == still.file_stem()).count() > 1;
        let png = out.path().join(if shared { format!("{name}.png") } else { format!("{stem}.png") });
        let img = rgb8(&png);
        let info = eyeadapt_io::read(still, &Default::default()).unwrap();
        assert_eq!((img.width() as usize, img.height() as usize), (info.frame.width(), info.frame.height()), "{name}");
        let values: Vec<u8> = img.as_raw().clone();
        let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len() as f64;
        let (lo, hi) = (values.iter().min().unwrap(), values.iter().max().unwrap());
        let clipped =
            img.pixels().filter(|p| p.0.contains(&255)).count() as f64 / f64::from(img.width() * img.height());
        assert!(hi > lo, "{name}: constant output");
        // Not black, not white: a night sky (StarField.exr) shows dark under the display stage, mean code 39.
        assert!((20.0..=235.0).contains(&mean), "{name}: mean code {mean:.1}");
        assert!(clipped < 0.02, "{name}: {:.2}% of pixels at the display peak", 100.0 * clipped);
        high_range_reads_dark_and_wide(&name, &info.frame, &img);
    }
    let leftovers: Vec<_> = std::fs::read_dir(out.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".part"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn daylight_under_the_anchored_stage_keeps_all_but_the_brightest_stills_pixels_below_the_knee() {
    // docs/model.md §13, "Daylight": every still whose plain exposure spans at least 100:1, scaled to a log-average
    // of 5000 cd/m², shows under `--display anchored` with less than 2% of its pixels above the shoulder's knee (0.6
    // of the peak; measured at most 1.5% over ../shared/data, bench/daylight.sh); the default leaves 1.4-44% there.
    let out = tempfile::tempdir().unwrap();
    let stills: Vec<PathBuf> = common::distinct_stills()
        .into_iter()
        .filter(|p| high_range(&eyeadapt_io::read(p, &Default::default()).unwrap().frame))
        .collect();
    assert!(!stills.is_empty());
    let mut args: Vec<String> = ["map", "--display", "anchored", "--scene-luminance", "5000", "--out-dir"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.push(out.path().display().to_string());
    args.extend(stills.iter().map(|p| p.display().to_string()));
    let o = Command::new(common::bin()).args(&args).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for still in &stills {
        let name = still.file_name().unwrap().to_string_lossy().to_string();
        let stem = still.file_stem().unwrap().to_string_lossy().to_string();
        let shared = stills.iter().filter(|p| p.file_stem() == still.file_stem()).count() > 1;
        let img = rgb8(&out.path().join(if shared { format!("{name}.png") } else { format!("{stem}.png") }));
        let knee = 0.6;
        let above =
            img.pixels().filter(|p| display_luminance(p) > knee).count() as f64 / f64::from(img.width() * img.height());
        assert!(above < 0.02, "{name}: {:.2}% above the knee", 100.0 * above);
    }
}

/// A still whose plain exposure spans at least 100:1 (p99 over p1 of its luminance).
fn high_range(scene: &eyeadapt_model::Frame) -> bool {
    let mut v: Vec<f64> = scene.pixels().iter().map(|&p| f64::from(eyeadapt_model::colour::photopic(p))).collect();
    v.sort_by(f64::total_cmp);
    v[v.len() * 99 / 100] >= 100.0 * v[v.len() / 100]
}

/// The display luminance of an 8-bit sRGB pixel, as a fraction of the peak.
fn display_luminance(p: &image::Rgb<u8>) -> f64 {
    let weights = [0.2126, 0.7152, 0.0722];
    (0..3).map(|i| weights[i] * common::srgb_linear(f64::from(p.0[i]))).sum()
}

/// The stills whose scene fills the display's range less than the display stage's aim says, with the reason.
const VEILED_BY_THEIR_SCENE: [(&str, &str); 1] =
    [("bigFogMap.hdr", "a street in fog: the fog itself veils the darkest percent (cars' shadows) to code 61")];

/// docs/model.md §13: a still whose plain exposure spans at least 100:1 (p99 over p1 of its luminance) shows with a
/// display-luminance p99/p1 of at least 20:1 and its darkest 1% at code 40 or below (8-bit sRGB grey).
fn high_range_reads_dark_and_wide(name: &str, scene: &eyeadapt_model::Frame, img: &image::RgbImage) {
    let percentiles = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 100], v[v.len() * 99 / 100])
    };
    if !high_range(scene) || VEILED_BY_THEIR_SCENE.iter().any(|(n, _)| *n == name) {
        return;
    }
    let shown = img.pixels().map(display_luminance).collect();
    let weights = [0.2126, 0.7152, 0.0722];
    let grey = img.pixels().map(|p| (0..3).map(|i| weights[i] * f64::from(p.0[i])).sum::<f64>()).collect();
    let ((d_lo, d_hi), (dark, _)) = (percentiles(shown), percentiles(grey));
    assert!(d_hi >= 20.0 * d_lo, "{name}: display p99/p1 {:.1}", d_hi / d_lo.max(1e-12));
    assert!(dark <= 40.0, "{name}: the darkest 1% at code {dark:.1}");
}

#[test]
fn every_output_format_of_the_bundled_example() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    for (name, extra) in [
        ("a.png", vec![]),
        ("b.png", vec!["--depth", "16"]),
        ("c.jpg", vec!["--quality", "80"]),
        ("d.tiff", vec![]),
        ("e.exr", vec![]),
    ] {
        let out = dir.path().join(name);
        let mut args = vec!["map", ex.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend(extra);
        let o = run(&args);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
    }
    let png8 = image::open(dir.path().join("a.png")).unwrap();
    assert_eq!(png8.color(), image::ColorType::Rgb8);
    assert_eq!((png8.width(), png8.height()), (322, 437));
    assert_eq!(image::open(dir.path().join("b.png")).unwrap().color(), image::ColorType::Rgb16);
    assert_eq!(image::open(dir.path().join("d.tiff")).unwrap().color(), image::ColorType::Rgb16);
    let jpg = rgb8(&dir.path().join("c.jpg"));
    let png = png8.to_rgb8();
    let mean_diff = jpg.as_raw().iter().zip(png.as_raw()).map(|(a, b)| f64::from(a.abs_diff(*b))).sum::<f64>()
        / png.as_raw().len() as f64;
    assert!(mean_diff < 6.0, "JPEG close to the PNG: {mean_diff}");
    assert!(std::fs::read(dir.path().join("a.png")).unwrap().windows(4).any(|w| w == b"sRGB"), "sRGB chunk");
    // EXR: display-linear cd/m², never above what the model gives, and with the SDR peak not applied.
    let exr = eyeadapt_io::read(&dir.path().join("e.exr"), &Default::default()).unwrap();
    let max = exr.frame.pixels().iter().flatten().fold(0.0f32, |a, &b| a.max(b));
    assert!(max > 100.0 && max.is_finite(), "the bright window exceeds a 100 cd/m² display: {max}");
    assert_eq!(exr.info.calibration.exr_white_luminance, Some(1.0));
}

#[test]
fn usage_errors_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let o = run(&["map", ex.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let copy = dir.path().join("scene.exr");
    std::fs::copy(&ex, &copy).unwrap();
    let before = std::fs::read(&copy).unwrap();
    let o = run(&["map", copy.to_str().unwrap(), "-o", copy.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("overwrite the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&copy).unwrap(), before, "the input is untouched");
    let o = run(&["map", copy.to_str().unwrap(), "-o", dir.path().join("x.bmp").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["map", copy.to_str().unwrap(), ex.to_str().unwrap(), "-o", "x.png"]);
    assert_eq!(o.status.code(), Some(2));
    // `=`: the value reaches the model's check (as two words clap would take -5 for an unknown flag).
    let o =
        run(&["map", copy.to_str().unwrap(), "-o", dir.path().join("y.png").to_str().unwrap(), "--display-peak=-5"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("display peak") && err.contains("-5") && !err.contains("unexpected argument"), "{err}");
    assert!(!dir.path().join("y.png").exists());
    let o = run(&["--help"]);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("Examples:"));
}

#[test]
fn a_broken_file_is_reported_and_the_batch_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.hdr");
    std::fs::write(&broken, b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100 +X 100\n\x02\x02").unwrap();
    let out = dir.path().join("out");
    let ex = example();
    let o = run(&["map", broken.to_str().unwrap(), ex.to_str().unwrap(), "--out-dir", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("broken.hdr") && err.contains("truncated"), "{err}");
    assert!(!err.contains("panicked"));
    assert!(out.join("desk.png").exists() && !out.join("broken.png").exists());
    // An OpenEXR file cut short says so, in those words (the exr crate's own are "reference to missing bytes").
    let cut = dir.path().join("cut.exr");
    let whole = std::fs::read(&ex).unwrap();
    std::fs::write(&cut, &whole[..whole.len() / 2]).unwrap();
    let cut_png = out.join("cut.png");
    for args in
        [vec!["info", cut.to_str().unwrap()], vec!["map", cut.to_str().unwrap(), "-o", cut_png.to_str().unwrap()]]
    {
        let err = stderr(&run(&args));
        assert!(err.contains("cut.exr") && err.contains("truncated"), "{args:?}: {err}");
        assert!(!err.contains("missing bytes"), "{err}");
    }
    let o = run(&["info", dir.path().join("missing.exr").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("missing.exr"));
}

#[test]
fn info_reports_calibration_in_precedence_order() {
    let json = |args: &[&str]| -> serde_json::Value {
        let o = run(args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    // An EXR with a whiteLuminance attribute and an RGBE with an EXPOSURE line, made from a corpus file: the corpus
    // holds no small file with either.
    let dir = tempfile::tempdir().unwrap();
    let plain = common::data("stills/rgbe/imagers_image1_128x85.hdr");
    let white = dir.path().join("white.exr");
    let frame = eyeadapt_io::read(&plain, &Default::default()).unwrap().frame;
    eyeadapt_io::write_exr(&white, &frame, Some(50.0)).unwrap();
    let exposed = dir.path().join("exposed.hdr");
    let rgbe = std::fs::read(&plain).unwrap();
    let at = rgbe.windows(2).position(|w| w == b"\n\n").unwrap() + 1;
    std::fs::write(&exposed, [&rgbe[..at], b"EXPOSURE=4\n", &rgbe[at..]].concat()).unwrap();
    let (white, exposed) = (white.to_str().unwrap(), exposed.to_str().unwrap());
    let v = json(&["info", "--json", white, exposed]);
    assert_eq!(v[0]["calibration"], "EXR whiteLuminance attribute");
    assert_eq!(v[0]["scale_cd_m2_per_unit"], 50.0);
    assert_eq!(v[1]["calibration"], "RGBE EXPOSURE header (179 / exposure)");
    assert_eq!(v[1]["scale_cd_m2_per_unit"], 179.0 / 4.0);
    let v = json(&["info", "--json", "--scale", "2", white]);
    assert_eq!((v[0]["calibration"].as_str(), v[0]["scale_cd_m2_per_unit"].as_f64()), (Some("--scale"), Some(2.0)));
    let v = json(&["info", "--json", "--scene-luminance", "100", white]);
    assert!((v[0]["log_average"].as_f64().unwrap() - 100.0).abs() < 0.5, "{}", v[0]["log_average"]);
    let v = json(&["info", "--json", plain.to_str().unwrap()]);
    assert_eq!(v[0]["calibration"], "default (Radiance's 179 lm/W)");
    assert_eq!(v[0]["scale_cd_m2_per_unit"], 179.0);
    // The same from files that real tools wrote: Tree.exr (OpenEXR), belgium.hdr (Radiance).
    if common::full("stills/exr/Tree.exr, stills/rgbe/belgium.hdr") {
        let (tree, belgium) = (common::data("stills/exr/Tree.exr"), common::data("stills/rgbe/belgium.hdr"));
        let v = json(&["info", "--json", tree.to_str().unwrap(), belgium.to_str().unwrap()]);
        assert_eq!(v[0]["calibration"], "EXR whiteLuminance attribute");
        assert_eq!(v[1]["calibration"], "RGBE EXPOSURE header (179 / exposure)");
        let f = v[0]["fraction_scotopic"].as_f64().unwrap()
            + v[0]["fraction_mesopic"].as_f64().unwrap()
            + v[0]["fraction_photopic"].as_f64().unwrap();
        assert!((f - 1.0).abs() < 1e-5);
        assert!(v[0]["dynamic_range_stops"].as_f64().unwrap() > 10.0);
    }
}

#[test]
fn dark_scene_is_desaturated_and_a_bright_one_keeps_its_colour() {
    let dir = tempfile::tempdir().unwrap();
    for (name, path) in common::files(&["stills/exr_codecs/tahoe128_zip.exr"], &["stills/exr/Carrots.exr"]) {
        let sat = |lum: &str| {
            let out = dir.path().join(format!("{}.{lum}.png", path.file_stem().unwrap().to_string_lossy()));
            let o = run(&["map", path.to_str().unwrap(), "-o", out.to_str().unwrap(), "--scene-luminance", lum]);
            assert!(o.status.success(), "{name}: {}", stderr(&o));
            saturation(&rgb8(&out))
        };
        let (night, dusk, day) = (sat("0.005"), sat("0.5"), sat("500"));
        assert!(day > 0.3, "{name}: daylight keeps colour: {day}");
        assert!(night < 0.05, "{name}: at 0.005 cd/m² only rods see: {night}");
        assert!(night < dusk && dusk < day, "{name}: {night} {dusk} {day}");
    }
}

#[test]
fn output_is_identical_for_any_thread_count_and_adaptation_map_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let (a, b, m) = (dir.path().join("a.png"), dir.path().join("b.png"), dir.path().join("adapt.exr"));
    let o = run(&[
        "--threads",
        "1",
        "map",
        ex.to_str().unwrap(),
        "-o",
        a.to_str().unwrap(),
        "--save-adaptation",
        m.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["map", "--threads", "2", ex.to_str().unwrap(), "-o", b.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let maps = exr::prelude::read_all_flat_layers_from_file(&m).unwrap();
    let names: Vec<String> = maps.layer_data[0].channel_data.list.iter().map(|c| c.name.to_string()).collect();
    assert_eq!(names, ["I_A_cone", "I_A_rod", "mesopic"]);
    let cone: Vec<f32> = maps.layer_data[0].channel_data.list[0].sample_data.values_as_f32().collect();
    assert!(cone.iter().all(|v| v.is_finite() && *v > 0.0));
}

/// Regression: RGBE exponents near 255 decode to ~3e38, which the calibration scale (179) sent to +Inf; the grid
/// then indexed out of bounds. Calibrated values are now bounded (MAX_SCENE_LUMINANCE).
#[test]
fn regression_huge_rgbe_exponents_do_not_overflow() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png");
    let src = common::data_dir().join("edge/rgbe/imagers_scale_exponents.hdr");
    let o = run(&["map", src.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rgb8(&out).dimensions(), (256, 8));
}

#[test]
fn header_sizes_over_the_limit_are_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png");
    let ex = example();
    let o = run(&["map", ex.to_str().unwrap(), "-o", out.to_str().unwrap(), "--max-pixels", "1000"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("too large") && stderr(&o).contains("desk.exr"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn a_batch_killed_at_any_point_leaves_only_complete_outputs() {
    let inputs = tempfile::tempdir().unwrap();
    let stills = common::batch(12, inputs.path());
    for delay_ms in [150u64, 400, 900] {
        let dir = tempfile::tempdir().unwrap();
        let mut args = vec!["map".to_string(), "--out-dir".into(), dir.path().display().to_string()];
        args.extend(stills.iter().cloned());
        let mut child = Command::new(common::bin()).args(&args).stderr(std::process::Stdio::null()).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL: no clean-up code runs
        child.wait().unwrap();
        for e in std::fs::read_dir(dir.path()).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if name.starts_with(".eyeadapt-") {
                continue; // an unfinished temporary file, never under a target's name
            }
            image::open(&p).unwrap_or_else(|err| panic!("killed after {delay_ms} ms: {name} is not complete: {err}"));
        }
    }
}

#[test]
fn existing_outputs_are_kept_unless_overwrite_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png");
    std::fs::write(&out, b"precious").unwrap();
    let ex = example();
    let o = run(&["map", ex.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--overwrite"));
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    let o = run(&["map", ex.to_str().unwrap(), "-o", out.to_str().unwrap(), "--overwrite"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rgb8(&out).dimensions(), (322, 437));
    let o = run(&["--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("--overwrite"));
}

#[test]
fn ctrl_c_stops_a_batch_after_the_current_file_and_says_what_was_written() {
    let (dir, inputs) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let stills = common::batch(20, inputs.path());
    let mut args = vec!["map".to_string(), "--out-dir".into(), dir.path().display().to_string()];
    args.extend(stills);
    let child = Command::new(common::bin()).args(&args).stderr(std::process::Stdio::piped()).spawn().unwrap();
    // Once the first output is there: the batch is under way, whatever the machine's speed and the files' sizes.
    let started = std::time::Instant::now();
    let outputs = || {
        std::fs::read_dir(dir.path())
            .unwrap()
            .filter(|e| !e.as_ref().unwrap().file_name().to_string_lossy().starts_with('.'))
            .count()
    };
    while outputs() == 0 {
        assert!(started.elapsed().as_secs() < 60, "no output after 60 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let sent = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    let written = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| !e.as_ref().unwrap().file_name().to_string_lossy().starts_with('.'))
        .count();
    assert!(err.contains(&format!("interrupted: {written} of 20 files written")), "{err}");
    assert!(written < 20, "stopped early: {written}");
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let p = e.unwrap().path();
        assert!(image::open(&p).is_ok(), "{} is complete", p.display());
    }
}

/// Regression: `eyeadapt info ... | head -1` panicked ("failed printing to stdout: Broken pipe") once the reader
/// closed the pipe. It must end quietly with exit code 0.
#[test]
fn info_into_a_closed_pipe_ends_quietly() {
    use std::io::{BufRead, BufReader};
    let inputs = tempfile::tempdir().unwrap();
    let stills = common::batch(12, inputs.path());
    let mut child = Command::new(common::bin())
        .arg("info")
        .args(&stills)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap(); // then the pipe is dropped
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(!first.is_empty());
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}
