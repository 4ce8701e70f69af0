//! The local eye-adaptation model of Ledda, Santos and Chalmers (2004), "A local model of eye adaptation for high
//! dynamic range images" (AFRIGRAPH 2004): pure math on f32 frames, no file formats.
//!
//! Where each part of the paper lives:
//!
//! | paper | module |
//! |---|---|
//! | scene units, cd/m² (docs/model.md §1) | [`calibration`] |
//! | Eq. (6), (7): photopic and scotopic luminance | [`colour`] |
//! | Eq. (8)-(10): local adaptation by the bilateral filter | [`local`], strategies in [`filter`] |
//! | Eq. (1)-(5): Naka-Rushton response, half-saturation | [`photoreceptor`] |
//! | Eq. (11): mesopic factor | [`mesopic`] |
//! | Eq. (12), (13): display inverse, colour, highlights | [`display`] |
//! | section 4 as a whole | [`operator`] |
//! | Eq. (14)-(17), Table 1: the time course of adaptation | [`temporal`] |
//! | section 5.2: per-pixel state over a sequence | [`adapter`] |
//! | beyond the paper: field of view, pixels per degree | [`fov`] |
//! | beyond the paper: acuity loss (Ward Larson et al. 1997, Shaler 1937), its Gaussian pyramid | [`acuity`], [`pyramid`] |
//! | beyond the paper: veiling glare (the CIE General Disability Glare equation, Vos and van den Berg 1999) | [`glare`] |
//! | beyond the paper, a depiction convention: the blue shift (Jensen et al. 2000, Thompson et al. 2002) | [`blueshift`] |
//! | section 6.1, Fig. 7-8: the dark- (TVI) and light-adaptation experiments, the phases fitted to them | [`validation`] |
//!
//! How passes are run (threads) is kept in [`schedule`], apart from the equations.
//!
//! ```
//! use eyeadapt_model::{filter::BilateralGrid, Frame, StaticOperator};
//!
//! // A 64×64 scene at 0.05 cd/m² (mesopic) with a bright 500 cd/m² square.
//! let mut scene = Frame::filled(64, 64, [0.05, 0.05, 0.05]).unwrap();
//! for y in 20..40 {
//!     for x in 20..40 {
//!         scene.pixels_mut()[y * 64 + x] = [500.0, 400.0, 300.0];
//!     }
//! }
//! let mapped = StaticOperator::default().map(&scene, &BilateralGrid::default()).unwrap();
//! let sdr = mapped.display.pixels().iter().map(|&p| StaticOperator::default().display.to_sdr(p));
//! assert!(sdr.into_iter().all(|p| p.iter().all(|c| (0.0..=1.0).contains(c))));
//! ```
#![deny(missing_docs)]

pub mod acuity;
pub mod adapter;
pub mod blueshift;
pub mod calibration;
pub mod colour;
pub mod display;
pub mod fastmath;
pub mod filter;
pub mod fov;
mod frame;
pub mod glare;
pub mod local;
pub mod mesopic;
pub mod operator;
pub mod photoreceptor;
pub mod pyramid;
pub mod scene_key;
pub mod schedule;
pub mod seen;
pub mod temporal;
pub mod validation;

pub use adapter::Adapter;
pub use frame::{Frame, Plane};
pub use operator::{Mapped, StaticOperator};

/// The model's one kind of error: invalid parameters or frames.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A parameter out of its range.
    #[error("invalid {name} = {value}: {why}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f32,
        /// What is wrong.
        why: &'static str,
    },
    /// A frame that cannot be processed.
    #[error("invalid frame: {0}")]
    InvalidFrame(String),
}

impl ModelError {
    fn invalid(name: &'static str, value: f32, why: &'static str) -> Self {
        Self::InvalidParameter { name, value, why }
    }
}
