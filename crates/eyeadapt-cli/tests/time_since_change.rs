//! The time-dependent commands count time from the change of light: a frame at `t` depends on `t`, on what the
//! eye saw before and for how long, and on the scene, never on which other times were asked for.

mod common;

use eyeadapt_model::Frame;
use std::path::{Path, PathBuf};

/// The bundled example, downsampled 4x, written to `dir` as `name` scaled by `k` (file units).
fn room(dir: &Path, name: &str, k: f32) -> PathBuf {
    let ex = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/desk.exr");
    let f = common::downsample(&eyeadapt_io::read(&ex, &Default::default()).unwrap().frame, 4);
    let f = Frame::new(f.width(), f.height(), f.pixels().iter().map(|p| p.map(|c| c * k)).collect()).unwrap();
    let path = dir.join(name);
    eyeadapt_io::write_exr(&path, &f, None).unwrap();
    path
}

fn ok(args: &[&str]) {
    let o = common::run(args);
    assert!(o.status.success(), "{args:?}: {}", common::stderr(&o));
}

fn simulate(scene: &Path, at: &str, out: &Path) {
    let (s, o) = (scene.to_str().unwrap(), out.to_str().unwrap());
    ok(&["simulate", "--before", "1000", "--scene", s, "--scene-luminance", "0.05", "--at", at, "-o", o]);
}

fn mean_code(path: &Path) -> f64 {
    let img = image::open(path).unwrap().to_rgb8();
    img.as_raw().iter().map(|&v| f64::from(v)).sum::<f64>() / img.as_raw().len() as f64
}

#[test]
fn a_simulated_frame_depends_on_its_time_alone() {
    let dir = tempfile::tempdir().unwrap();
    let scene = room(dir.path(), "room.exr", 1.0);
    let d = |name: &str| dir.path().join(name);
    simulate(&scene, "1m", &d("a"));
    simulate(&scene, "30s,1m", &d("b"));
    simulate(&scene, "1s,5s", &d("c"));
    simulate(&scene, "11s,15s", &d("e"));
    simulate(&scene, "0s", &d("z"));
    let bytes = |p: PathBuf| std::fs::read(p).unwrap();
    assert_eq!(bytes(d("a/00_1m.png")), bytes(d("b/01_1m.png")), "1 min alone = 1 min after 30 s");
    assert_ne!(bytes(d("c/01_5s.png")), bytes(d("e/01_15s.png")), "5 s and 15 s after the change differ");
    assert!(
        mean_code(&d("a/00_1m.png")) > 2.0 * mean_code(&d("z/00_0s.png")),
        "a minute after the lights go off the eye has recovered from the moment of the change"
    );
}

#[test]
fn start_adapted_to_a_file_keeps_the_files_own_calibration() {
    // The sequence is the room at night (calibrated to a log-average of 0.05 cd/m²); before it the eye saw the
    // same room lit, calibrated by its own file (179 cd/m² per unit). The first frame must show the change: darker
    // than with the eye adapted to the night room itself.
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("in");
    std::fs::create_dir_all(&frames).unwrap();
    for i in 1..=2 {
        room(&frames, &format!("night.{i:04}.exr"), 1.0);
    }
    let lit = room(dir.path(), "lit.exr", 1.0);
    let run = |before: Option<&Path>, out: &str| {
        let pattern = dir.path().join(out).join("f.%04d.png");
        let mut args = vec!["sequence", frames.to_str().unwrap(), "-o", pattern.to_str().unwrap()];
        args.extend(["--scene-luminance", "0.05", "--fps", "1"]);
        if let Some(b) = before {
            args.extend(["--start-adapted-to", b.to_str().unwrap()]);
        }
        ok(&args);
        mean_code(&dir.path().join(out).join("f.0001.png"))
    };
    let adapted = run(None, "same");
    let after_light = run(Some(&lit), "after");
    assert!(after_light < 0.5 * adapted, "the change of light shows: {after_light} vs {adapted}");
}
