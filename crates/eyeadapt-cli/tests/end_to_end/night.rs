//! Night vision beyond the paper: `--fov`, `--acuity`, `--glare`, `--blue-shift` and `--human` on `map`, `sequence`,
//! `simulate`, `info`.

use crate::common;

use std::path::{Path, PathBuf};

fn desk() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/desk.exr")
}

/// An 8-bit PNG's samples, its row length in samples and its samples per pixel.
fn png_samples(path: &Path) -> (Vec<u8>, usize, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let per = info.color_type.samples();
    (buf, info.width as usize * per, per)
}

/// Detail: the mean absolute difference between horizontal neighbours' samples, in 8-bit steps.
fn detail(path: &Path) -> f64 {
    let (s, stride, per) = png_samples(path);
    let diffs: Vec<f64> = s
        .chunks(stride)
        .flat_map(|row| row.windows(per + 1).map(move |w| (f64::from(w[0]) - f64::from(w[per])).abs()))
        .collect();
    diffs.iter().sum::<f64>() / diffs.len() as f64
}

fn map(out: &Path, extra: &[&str]) {
    let (input, out) = (desk(), out.to_str().unwrap().to_string());
    let mut args = vec!["map", input.to_str().unwrap(), "-o", &out];
    args.extend_from_slice(extra);
    let o = common::run(&args);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

#[test]
fn acuity_keeps_a_daylight_scene_and_blurs_a_night_one() {
    // desk.exr is 322 px wide; over 5° that is 64.4 px/°, Nyquist 32.2 cycles/°: R(L) falls below it under about
    // 1 cd/m². At a log-average of 300 cd/m² nearly all of it stays sharp; at 0.003 cd/m² (R about 3 cycles/°) detail
    // goes.
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name);
    for (lum, name) in [("300", "day"), ("0.003", "night")] {
        let common = ["--scene-luminance", lum, "--fov", "5"];
        map(&at(&format!("{name}.png")), &common);
        map(&at(&format!("{name}-acuity.png")), &[&common[..], &["--acuity"]].concat());
    }
    let (day, day_acuity) = (png_samples(&at("day.png")).0, png_samples(&at("day-acuity.png")).0);
    let mut steps: Vec<i32> = day.iter().zip(&day_acuity).map(|(&a, &b)| (i32::from(a) - i32::from(b)).abs()).collect();
    steps.sort_unstable();
    assert!(steps[steps.len() * 99 / 100] <= 1, "daylight p99 {} steps", steps[steps.len() * 99 / 100]);
    let (night, night_acuity) = (detail(&at("night.png")), detail(&at("night-acuity.png")));
    assert!(night_acuity < 0.5 * night, "night detail {night} -> {night_acuity}");
}

#[test]
fn simulate_acuity_follows_dark_adaptation() {
    // After 5 min at 1000 cd/m², 1 s into a 0.003 cd/m² scene the cones are still adapted near 1000 cd/m² (R above
    // the pixels' Nyquist frequency): the frame is as without --acuity. After 40 min they have adapted: detail lost.
    let dir = tempfile::tempdir().unwrap();
    let (input, base) = (desk(), dir.path());
    for (sub, extra) in [("plain", None), ("acuity", Some("--acuity"))] {
        let out = base.join(sub);
        let mut args = vec![
            "simulate",
            "--before",
            "1000",
            "--scene",
            input.to_str().unwrap(),
            "--scene-luminance",
            "0.003",
            "--at",
            "1s,40m",
            "--fov",
            "5",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = common::run(&args);
        assert!(o.status.success(), "{}", common::stderr(&o));
    }
    let frames = |sub: &str| {
        let mut f: Vec<PathBuf> = std::fs::read_dir(base.join(sub)).unwrap().map(|e| e.unwrap().path()).collect();
        f.sort();
        f
    };
    let (plain, acuity) = (frames("plain"), frames("acuity"));
    assert_eq!(plain.len(), 2);
    assert_eq!(std::fs::read(&plain[0]).unwrap(), std::fs::read(&acuity[0]).unwrap(), "1 s frame blurred");
    let (sharp, seen) = (detail(&plain[1]), detail(&acuity[1]));
    assert!(seen < 0.5 * sharp, "40 min detail {sharp} -> {seen}");
}

#[test]
fn info_reports_the_field_of_view() {
    let input = desk();
    let o = common::run(&["info", input.to_str().unwrap(), "--json", "--fov", "360"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[0]["fov_degrees"], 360.0);
    // 322 px over 360°.
    assert!((v[0]["pixels_per_degree"].as_f64().unwrap() - 322.0 / 360.0).abs() < 1e-6);
    let o = common::run(&["info", input.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("60° wide, 5.4 px/°"), "default fov not shown");
    assert!(!text.contains("--fov 360"), "no panorama hint for a portrait picture: {text}");
    // A 2:1 picture, the shape of an equirectangular panorama, gets the hint unless --fov 360 is given.
    let dir = tempfile::tempdir().unwrap();
    let pano = dir.path().join("pano.exr");
    eyeadapt_io::write_exr(&pano, &eyeadapt_model::Frame::filled(64, 32, [1.0; 3]).unwrap(), None).unwrap();
    let info = |extra: &[&str]| {
        let o = common::run(&[&["info", pano.to_str().unwrap()], extra].concat());
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    assert!(info(&[]).contains("if it is one, give --fov 360"), "{}", info(&[]));
    assert!(!info(&["--fov", "360"]).contains("give --fov 360"), "{}", info(&["--fov", "360"]));
}

#[test]
fn a_field_of_view_outside_0_to_360_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    for fov in ["0", "-5", "361"] {
        let o = common::run(&["map", desk().to_str().unwrap(), "-o", out.to_str().unwrap(), "--fov", fov]);
        assert_eq!(o.status.code(), Some(2), "{fov}: {}", common::stderr(&o));
        assert!(!out.exists());
    }
}

#[test]
fn sequence_acuity_blurs_a_night_sequence_seen_adapted() {
    // Two frames of desk.exr at 0.003 cd/m² over 5°, the eye adapted to the first frame: both lose detail with
    // --acuity, as `map --acuity` does.
    let dir = tempfile::tempdir().unwrap();
    let input = desk();
    let input = input.to_str().unwrap();
    for (sub, extra) in [("plain", None), ("acuity", Some("--acuity"))] {
        let out = dir.path().join(sub).join("f.%02d.png");
        std::fs::create_dir(dir.path().join(sub)).unwrap();
        let mut args =
            vec!["sequence", input, input, "-o", out.to_str().unwrap(), "--scene-luminance", "0.003", "--fov", "5"];
        args.extend(extra);
        let o = common::run(&args);
        assert!(o.status.success(), "{}", common::stderr(&o));
    }
    for frame in ["f.01.png", "f.02.png"] {
        let (sharp, seen) =
            (detail(&dir.path().join("plain").join(frame)), detail(&dir.path().join("acuity").join(frame)));
        assert!(seen < 0.5 * sharp, "{frame}: detail {sharp} -> {seen}");
    }
}

/// The luminance-weighted 8-bit grey of a PNG's pixels (`0.2126 R + 0.7152 G + 0.0722 B` of the codes).
fn greys(path: &Path) -> Vec<f64> {
    let (s, _, per) = png_samples(path);
    s.chunks(per).map(|p| 0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2])).collect()
}

#[test]
fn glare_brightens_the_dark_surround_of_a_bright_window() {
    // desk.exr at a log-average of 0.5 cd/m²: its stained-glass window, up to 320 cd/m², is far brighter than the
    // dark carved desk below it. The display shows the window compressed, so its veil appears: the darkest tenth of
    // the picture brightens by half or more, the window itself (the brightest tenth) by under 5%.
    let dir = tempfile::tempdir().unwrap();
    let (plain, veiled) = (dir.path().join("plain.png"), dir.path().join("glare.png"));
    map(&plain, &["--scene-luminance", "0.5"]);
    map(&veiled, &["--scene-luminance", "0.5", "--glare"]);
    let (a, b) = (greys(&plain), greys(&veiled));
    let mut order: Vec<usize> = (0..a.len()).collect();
    order.sort_by(|&i, &j| a[i].total_cmp(&a[j]));
    let tenth = a.len() / 10;
    // Display light, not codes: under the display stage the darkest tenth sits near black, where a code step is a
    // large share of the light, so the rise is measured as a ratio of the mean linear light (sRGB decoded).
    let light = common::srgb_linear;
    let rise = |idx: &[usize]| {
        let (before, after): (f64, f64) =
            idx.iter().map(|&i| (light(a[i]), light(b[i]))).fold((0.0, 0.0), |s, v| (s.0 + v.0, s.1 + v.1));
        after / before
    };
    let (dark, bright) = (rise(&order[..tenth]), rise(&order[a.len() - tenth..]));
    assert!(dark > 1.5, "the darkest tenth's light rose {dark} times");
    assert!((bright - 1.0).abs() < 0.05, "the window's light changed {bright} times, the dark's {dark}");
}

#[test]
fn glare_barely_changes_a_scene_without_light_sources() {
    // Carrots.exr: vegetables and a colour chart under soft light, 6.9 stops. The display keeps its contrasts, and
    // the eye that sees the display scatters them as the eye in the room did: half the samples do not change at all,
    // 99% by at most 6 codes (at the edges between regions the model adapts to apart). Without the display's own veil
    // taken off, the full veil changes 99% by up to 15 codes.
    let input = common::data("stills/exr/Carrots.exr");
    let dir = tempfile::tempdir().unwrap();
    let (plain, veiled) = (dir.path().join("plain.png"), dir.path().join("glare.png"));
    for (out, extra) in [(&plain, None), (&veiled, Some("--glare"))] {
        let mut args = vec!["map", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend(extra);
        let o = common::run(&args);
        assert!(o.status.success(), "{}", common::stderr(&o));
    }
    let (a, b) = (png_samples(&plain).0, png_samples(&veiled).0);
    let mut steps: Vec<i32> = a.iter().zip(&b).map(|(&x, &y)| (i32::from(x) - i32::from(y)).abs()).collect();
    steps.sort_unstable();
    let (p50, p99) = (steps[steps.len() / 2], steps[steps.len() * 99 / 100]);
    assert!(p50 == 0 && p99 <= 6, "p50 {p50}, p99 {p99} steps");
}

#[test]
fn human_is_acuity_and_glare() {
    let dir = tempfile::tempdir().unwrap();
    let (human, both) = (dir.path().join("human.png"), dir.path().join("both.png"));
    let common = ["--scene-luminance", "0.003", "--fov", "5"];
    map(&human, &[&common[..], &["--human"]].concat());
    map(&both, &[&common[..], &["--acuity", "--glare"]].concat());
    assert_eq!(std::fs::read(&human).unwrap(), std::fs::read(&both).unwrap());
    // And it is neither alone.
    let acuity = dir.path().join("acuity.png");
    map(&acuity, &[&common[..], &["--acuity"]].concat());
    assert_ne!(std::fs::read(&human).unwrap(), std::fs::read(&acuity).unwrap());
}

#[test]
fn a_bad_glare_age_or_pigment_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let input = desk();
    for (args, says) in [
        (vec!["--glare", "--glare-age", "130"], "glare age"),
        (vec!["--glare", "--glare-age", "-1"], "glare age"),
        (vec!["--human", "--glare-age", "nan"], "glare age"),
        (vec!["--glare", "--glare-pigment", "2"], "glare pigment"),
        (vec!["--glare-age", "40"], "--glare"),
    ] {
        let mut line = vec!["map", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
        line.extend(&args);
        let o = common::run(&line);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", common::stderr(&o));
        assert!(common::stderr(&o).contains(says), "{args:?}: {}", common::stderr(&o));
        assert!(!out.exists());
    }
}

#[test]
fn map_verbose_and_info_report_glare_and_blue_shift() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let input = desk();
    let o = common::run(&[
        "map",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-v",
        "--glare",
        "--glare-age",
        "70",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let said = common::stderr(&o);
    // 70 years: the scattered share is 46.7% (the PSF's integral, glare.rs).
    assert!(said.contains("glare on (70 years, pigment 0.5: 46.7%"), "{said}");
    assert!(said.contains("blue shift off"), "{said}");
    let o = common::run(&["info", input.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((v[0]["glare_scattered_fraction"].as_f64().unwrap() - 0.3608).abs() < 5e-4);
}

#[test]
fn blue_shift_turns_a_night_scene_blue() {
    // At 0.003 cd/m² the rods carry nearly everything: with --blue-shift the picture's blue exceeds its red.
    let dir = tempfile::tempdir().unwrap();
    let (plain, blue) = (dir.path().join("plain.png"), dir.path().join("blue.png"));
    map(&plain, &["--scene-luminance", "0.003"]);
    map(&blue, &["--scene-luminance", "0.003", "--blue-shift"]);
    let tint = |path: &Path| {
        let (s, _, per) = png_samples(path);
        s.chunks(per).map(|p| f64::from(p[2]) - f64::from(p[0])).sum::<f64>() / (s.len() / per) as f64
    };
    let (before, after) = (tint(&plain), tint(&blue));
    assert!(after > before + 10.0, "blue minus red: {before} -> {after} codes");
}

#[test]
fn sequence_and_simulate_take_glare() {
    // The veil reaches the time-dependent operator through the same options.
    let dir = tempfile::tempdir().unwrap();
    let input = desk();
    let input = input.to_str().unwrap();
    for (sub, extra) in [("plain", None), ("glare", Some("--glare"))] {
        let out = dir.path().join(sub);
        let mut args = vec![
            "simulate",
            "--before",
            "1000",
            "--scene",
            input,
            "--scene-luminance",
            "0.5",
            "--at",
            "10m",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = common::run(&args);
        assert!(o.status.success(), "{}", common::stderr(&o));
    }
    let frame = |sub: &str| std::fs::read_dir(dir.path().join(sub)).unwrap().next().unwrap().unwrap().path();
    let (a, b) = (greys(&frame("plain")), greys(&frame("glare")));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(mean(&b) > mean(&a) + 1.0, "simulate: {} -> {}", mean(&a), mean(&b));
    // And `sequence`: its frames veiled as `simulate`'s, brighter than without the glare.
    let sequence = |sub: &str, extra: &[&str]| {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
        let out = dir.path().join(sub).join("f.%02d.png");
        let args = [&["sequence", input, input, "-o", out.to_str().unwrap(), "--scene-luminance", "0.5"], extra];
        let o = common::run(&args.concat());
        assert!(o.status.success(), "{}", common::stderr(&o));
        greys(&dir.path().join(sub).join("f.02.png"))
    };
    let (a, b) = (sequence("seq_plain", &[]), sequence("seq_glare", &["--glare"]));
    assert!(mean(&b) > mean(&a) + 1.0, "sequence: {} -> {}", mean(&a), mean(&b));
}
