//! `eyeadapt`, the command-line tool, as a library: the binary (`src/main.rs`) and the fuzz target (`fuzz/`) run the
//! same code. [`main_with_args`] is the whole program; [`run`] is one parsed command line without the process-wide
//! set-up, so that it can be called many times in one process. Errors map to exit codes: 0 all done, 1 some files
//! failed, 2 usage, 130 interrupted.
//!
//! ```no_run
//! let code = eyeadapt_cli::main_with_args(["eyeadapt", "map", "scene.hdr", "-o", "scene.png"]);
//! # let _ = code;
//! ```

pub mod args;
pub mod device_choice;
mod duration;
mod frames;
mod info;
mod interrupt;
mod map;
mod plot;
mod scene;
mod sequence;
mod simulate;
mod stdout;
mod usage;
mod validate;
mod video;
mod view;

pub use args::Cli;
pub use info::json as info_json;
pub use scene::{load, read, Scene};
pub use usage::is_usage;

use clap::Parser;
use std::ffi::OsString;
use std::process::ExitCode;

/// The program: parse `args` (the first one is the program's name), install the Ctrl-C handler, size the global
/// thread pool by `--threads`, then [`run`]. Call it once per process: the pool can be sized only once.
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    interrupt::install();
    if let Some(n) = cli.threads {
        if n == 0 || rayon::ThreadPoolBuilder::new().num_threads(n).build_global().is_err() {
            eprintln!("error: --threads must be at least 1");
            return ExitCode::from(2);
        }
    }
    run(&cli)
}

/// What a command did, when it did not fail as a whole.
#[derive(Debug)]
pub enum Done {
    /// `map` and `info`: every file was tried; this many failed (each reported on stderr). With one input, its
    /// failure is the command's error instead.
    Files {
        /// Files that failed.
        failed: usize,
    },
    /// `sequence`, `simulate`, `validate` and `view`: what was done, for the terminal.
    Summary(String),
}

/// Execute one parsed command line and return what it did, or the error that stopped it ([`is_usage`] tells a
/// usage error; an [`eyeadapt_io::Error`] in its chain names a file it could not read or write). Touches no
/// process-wide state, as [`run`].
pub fn execute(cli: &Cli) -> anyhow::Result<Done> {
    let files = |failed| Done::Files { failed };
    Ok(match &cli.command {
        args::Command::Map(a) => files(map::run(a, cli.verbose, cli.overwrite)?),
        args::Command::Info(a) => files(info::run(a)?),
        args::Command::Sequence(a) => {
            let n = sequence::run(a, cli.overwrite, cli.verbose)?;
            Done::Summary(format!("wrote {} to {}", frames::count(n), a.output.display()))
        }
        args::Command::Simulate(a) => {
            let v = simulate::run(a, cli.overwrite, cli.verbose)?;
            Done::Summary(format!("wrote {} to {}", frames::count(v.len()), a.output.display()))
        }
        args::Command::Validate(args::ValidateCommand::Tvi(a)) => Done::Summary(validate::tvi(a, cli.overwrite)?),
        args::Command::Validate(args::ValidateCommand::Curves(a)) => Done::Summary(validate::curves(a, cli.overwrite)?),
        args::Command::Validate(args::ValidateCommand::Light(a)) => Done::Summary(validate::light(a, cli.overwrite)?),
        args::Command::View(a) => Done::Summary(view::run(a)?),
    })
}

/// Run one parsed command line: [`execute`], its summary printed on stdout and its error on stderr, as an exit
/// code. Touches no process-wide state, so it may run many times in one process: `--threads` is left to
/// [`main_with_args`] (here the work runs on the current global pool) and no Ctrl-C handler is installed. As in the
/// binary, a closed stdout pipe (`eyeadapt info | head`) ends the process quietly.
pub fn run(cli: &Cli) -> ExitCode {
    match execute(cli) {
        Ok(Done::Files { failed: 0 }) => ExitCode::SUCCESS,
        Ok(Done::Files { .. }) => ExitCode::from(1),
        Ok(Done::Summary(summary)) => {
            stdout::print(&format!("{}\n", summary.trim_end()));
            ExitCode::SUCCESS
        }
        Err(e) => failure(&e),
    }
}

/// Report an error: exit 2 for a usage error, 130 for an interruption, 1 otherwise.
fn failure(e: &anyhow::Error) -> ExitCode {
    if e.is::<interrupt::Interrupted>() {
        eprintln!("{e}");
        return ExitCode::from(interrupt::EXIT_CODE);
    }
    eprintln!("error: {e:#}");
    ExitCode::from(if usage::is_usage(e) { 2 } else { 1 })
}
