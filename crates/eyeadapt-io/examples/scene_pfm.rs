//! The scene as eyeadapt reads it (working space, repaired samples) as a little-endian PFM, for tools that read
//! PFM: the HDR reference of `bench/tmqi.sh`, the same for every tone mapper it compares.
//! `cargo run --release -p eyeadapt-io --example scene_pfm -- scene.exr scene.pfm`

use std::io::Write;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, output] = args.as_slice() else {
        return Err("usage: scene_pfm IN OUT.pfm".into());
    };
    let image = eyeadapt_io::read(Path::new(input), &eyeadapt_io::ReadOptions::default())?;
    let (w, h) = (image.frame.width(), image.frame.height());
    let mut out = std::io::BufWriter::new(std::fs::File::create(output)?);
    write!(out, "PF\n{w} {h}\n-1.0\n")?;
    // PFM rows run bottom to top.
    for row in image.frame.pixels().chunks(w).rev() {
        for c in row.iter().flatten() {
            out.write_all(&c.to_le_bytes())?;
        }
    }
    out.flush()?;
    Ok(())
}
