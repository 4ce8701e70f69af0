//! The options of one render, as the viewer's query gives them ([`super::api`] turns the query into a command line)
//! and [`super::render`] executes them: the commands' own [`InputArgs`] and [`ModelArgs`], and `simulate`'s time.

use crate::args::{InputArgs, ModelArgs, TimeCourseArg};
use clap::Parser;

/// The options of a render, as clap parses them from the query.
#[derive(Parser, Debug)]
#[command(name = "render", no_binary_name = true, disable_help_flag = true, disable_version_flag = true)]
pub struct Options {
    /// The file (given by the server, never by the request) and its reading and calibration.
    #[command(flatten)]
    pub input: InputArgs,
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Time since the light changed, as `simulate --at` (one time): the eye `t` after `before`.
    #[arg(long, value_name = "DURATION", value_parser = crate::args::duration, requires = "before")]
    pub t: Option<f64>,
    /// What the eye saw before the change, cd/m² (`simulate --before`; a luminance, not a file).
    #[arg(long, value_name = "CD_M2", value_parser = luminance, requires = "t", allow_negative_numbers = true)]
    pub before: Option<f32>,
    /// How long the eye saw it (`simulate --before-duration`).
    #[arg(long, value_name = "DURATION", value_parser = crate::args::duration, default_value = "5m", requires = "t")]
    pub before_duration: f64,
    /// Time course of adaptation (`simulate --time-course`).
    #[arg(long, value_enum, default_value_t = TimeCourseArg::Paper, requires = "t")]
    pub time_course: TimeCourseArg,
}

impl Options {
    /// The options of a render of `path` with nothing set: what a page asks for first.
    pub fn defaults(path: &std::path::Path) -> Self {
        Self::try_parse_from([path.as_os_str()]).expect("a lone path parses")
    }
}

/// `before`: as `simulate --before`, but only a luminance.
fn luminance(text: &str) -> Result<f32, String> {
    match crate::args::before(text)? {
        crate::args::Before::Luminance(l) => Ok(l),
        crate::args::Before::File(_) => {
            Err(format!("'{text}' is not a luminance (the viewer reads only the files on its command line)"))
        }
    }
}
