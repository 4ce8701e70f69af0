//! A plain linear exposure of an HDR file, clipped, as a camera would show it: the "before" picture of the README.
//! `cargo run --release -p eyeadapt-io --example linear -- examples/desk.exr 0.5 docs/desk-linear.png` scales so
//! that the image's log-average lands at the given display-relative value.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, key, output] = args.as_slice() else {
        return Err("usage: linear IN KEY OUT.png".into());
    };
    let key: f32 = key.parse()?;
    let image = eyeadapt_io::read(Path::new(input), &eyeadapt_io::ReadOptions::default())?;
    let avg = eyeadapt_model::calibration::log_average(&image.frame).ok_or("black image")?;
    let pixels: Vec<[f32; 3]> = image.frame.pixels().iter().map(|p| p.map(|c| (c * key / avg).min(1.0))).collect();
    let (w, h) = (image.frame.width(), image.frame.height());
    eyeadapt_io::write_sdr(Path::new(output), w, h, &pixels, eyeadapt_io::SdrFormat::Png8)?;
    Ok(())
}
