//! Image containers the model works on: a three-channel [`Frame`] and a one-channel [`Plane`].

use crate::ModelError;

/// A linear RGB image, row-major, top row first.
///
/// Inside the model the channels are linear Rec. 709 / sRGB primaries (D65 white) and the values are luminance in
/// cd/m² (after [`crate::calibration`]); readers may hold file units in it before calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    width: usize,
    height: usize,
    pixels: Vec<[f32; 3]>,
}

impl Frame {
    /// A frame from its pixels; fails if `pixels.len() != width * height` or the frame is empty.
    pub fn new(width: usize, height: usize, pixels: Vec<[f32; 3]>) -> Result<Self, ModelError> {
        check_size(width, height, pixels.len())?;
        Ok(Self { width, height, pixels })
    }

    /// A frame of one colour.
    pub fn filled(width: usize, height: usize, rgb: [f32; 3]) -> Result<Self, ModelError> {
        Self::new(width, height, vec![rgb; width.saturating_mul(height)])
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The pixels, row-major.
    pub fn pixels(&self) -> &[[f32; 3]] {
        &self.pixels
    }

    /// The pixels, row-major, for writing.
    pub fn pixels_mut(&mut self) -> &mut [[f32; 3]] {
        &mut self.pixels
    }

    /// The pixels, consuming the frame.
    pub fn into_pixels(self) -> Vec<[f32; 3]> {
        self.pixels
    }
}

/// A one-channel image (luminance, adaptation level, ...), row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Plane {
    width: usize,
    height: usize,
    values: Vec<f32>,
}

impl Plane {
    /// A plane from its values; fails if `values.len() != width * height` or the plane is empty.
    pub fn new(width: usize, height: usize, values: Vec<f32>) -> Result<Self, ModelError> {
        check_size(width, height, values.len())?;
        Ok(Self { width, height, values })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The values, row-major.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The value at column `x`, row `y`.
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.values[y * self.width + x]
    }
}

fn check_size(width: usize, height: usize, len: usize) -> Result<(), ModelError> {
    if width == 0 || height == 0 {
        return Err(ModelError::InvalidFrame(format!("empty frame {width}x{height}")));
    }
    if width.checked_mul(height) != Some(len) {
        return Err(ModelError::InvalidFrame(format!("{len} samples for a {width}x{height} frame")));
    }
    Ok(())
}
