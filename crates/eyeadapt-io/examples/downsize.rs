//! Box-downsample an HDR file by an integer factor and save it as a half-float EXR in the same units.
//! This is how `examples/desk.exr` was made from openexr-images' `ScanLines/Desk.exr` (BSD-3-Clause):
//! `cargo run --release -p eyeadapt-io --example downsize -- Desk.exr 2 examples/desk.exr`.

use eyeadapt_model::Frame;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, factor, output] = args.as_slice() else {
        return Err("usage: downsize IN FACTOR OUT.exr".into());
    };
    let f: usize = factor.parse()?;
    let image = eyeadapt_io::read(Path::new(input), &eyeadapt_io::ReadOptions::default())?;
    let (w, h) = (image.frame.width() / f, image.frame.height() / f);
    let src = image.frame.pixels();
    let mut out = vec![[0.0f32; 3]; w * h];
    for (i, o) in out.iter_mut().enumerate() {
        let (x, y) = (i % w, i / w);
        for dy in 0..f {
            for dx in 0..f {
                let p = src[(y * f + dy) * image.frame.width() + x * f + dx];
                (0..3).for_each(|c| o[c] += p[c] / (f * f) as f32);
            }
        }
    }
    eyeadapt_io::write_exr(Path::new(output), &Frame::new(w, h, out)?, None)?;
    Ok(())
}
