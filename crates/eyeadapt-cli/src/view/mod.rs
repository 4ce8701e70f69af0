//! `eyeadapt view`: a local web server that shows HDR files through the model, live as its options change.
//!
//! - [`http`]: the request head, bounded, and the responses;
//! - [`server`]: the listener on 127.0.0.1, its pool of connection threads and its bounds;
//! - [`api`]: the checks on every request (Host, Origin, token) and the routes; query options parsed by clap
//!   into the commands' own argument types;
//! - [`render`]: the pictures, by `map`'s and `simulate`'s own functions, and what is kept of them;
//! - `page/`: the page, its script and style, built into the binary.
//!
//! The URL carries a random token of 128 bits that every request must carry; the Host header must be the
//! server's own (a page of another site whose name was rebound to 127.0.0.1 cannot read the answers); files are
//! named by their place on the command line, never by a path from the request.

pub mod api;
pub mod http;
pub mod options;
pub mod render;
pub mod server;

use crate::args::ViewArgs;
use crate::usage::Usage;
use anyhow::{Context, Result};
use std::sync::Arc;

/// Bytes of randomness in the token (128 bits).
const TOKEN_BYTES: usize = 16;

/// A fresh token: [`TOKEN_BYTES`] random bytes from the system, in hex.
fn token() -> Result<String> {
    let mut bytes = [0u8; TOKEN_BYTES];
    getrandom::fill(&mut bytes).map_err(|e| anyhow::anyhow!("no randomness for the token: {e}"))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Check and describe the files of the command line: each is read and calibrated as a render with no options set
/// would, so that a missing or broken file is an error before the server starts. The first, the first shown, is
/// kept by `renderer` as read.
fn files(args: &ViewArgs, renderer: &render::Renderer) -> Result<Vec<api::FileInfo>> {
    let mut out = Vec::with_capacity(args.files.len());
    for (index, path) in args.files.iter().enumerate() {
        if path.is_dir() {
            return Err(Usage(format!(
                "{}: a folder; view takes files (e.g. '{}'/*.exr)",
                path.display(),
                path.display()
            ))
            .into());
        }
        let options = options::Options::defaults(path);
        let (image, calibration) = crate::scene::read(path, &options.input)?;
        let kept = (index == 0).then(|| image.clone());
        let s = crate::scene::calibrated(image, calibration);
        let log_average = eyeadapt_model::calibration::log_average(&s.frame).unwrap_or(0.0);
        out.push(api::FileInfo {
            index,
            name: path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned()),
            width: s.frame.width(),
            height: s.frame.height(),
            log_average_cd_m2: log_average,
            calibration: s.calibration.source.to_string(),
        });
        if let Some(image) = kept {
            renderer.keep_image(index, &options, image);
        }
    }
    Ok(out)
}

/// Run `view` until Ctrl-C: the URL is the first line on stdout.
pub fn run(args: &ViewArgs) -> Result<String> {
    let renderer = render::Renderer::new(args.files.clone());
    let files = files(args, &renderer)?;
    let server =
        server::Server::bind(args.port).with_context(|| format!("cannot listen on 127.0.0.1:{}", args.port))?;
    let port = server.port()?;
    let app = Arc::new(api::App { token: token()?, port, files, paths: args.files.clone(), renderer });
    let url = format!("http://127.0.0.1:{port}/?token={}", app.token);
    crate::stdout::print(&format!("{url}\n"));
    eprintln!("eyeadapt view: {} file(s) at {url} (Ctrl-C to stop)", app.files.len());
    if !args.no_open {
        if let Err(e) = opener::open_browser(&url) {
            eprintln!("eyeadapt view: could not open a browser ({e}); open the URL above");
        }
    }
    crate::interrupt::on_stop_say("stopping the viewer after the requests under way");
    server.serve(app, crate::interrupt::requested).context("serving")?;
    Ok("eyeadapt view: stopped".into())
}
