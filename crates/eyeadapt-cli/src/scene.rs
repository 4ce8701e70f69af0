//! Loading a file as a scene in cd/m²: read, then calibrate (MODEL.md §1).

use crate::args::InputArgs;
use anyhow::{Context, Result};
use eyeadapt_io::ImageInfo;
use eyeadapt_model::calibration::{self, Calibration};
use eyeadapt_model::Frame;
use std::path::Path;

/// A file read and calibrated.
pub struct Scene {
    /// What the file said.
    pub info: ImageInfo,
    /// The calibration used.
    pub calibration: Calibration,
    /// Linear Rec. 709 RGB in cd/m².
    pub frame: Frame,
}

/// Read `path` and calibrate it as `input` says.
pub fn load(path: &Path, input: &InputArgs) -> Result<Scene> {
    let image = eyeadapt_io::read(path, &input.read_options())?;
    let calibration = calibration::resolve(input.calibration(), image.info.calibration, &image.frame)
        .with_context(|| format!("{}: calibration", path.display()))?;
    let mut frame = image.frame;
    calibration::to_luminance(&mut frame, calibration.scale);
    Ok(Scene { info: image.info, calibration, frame })
}
