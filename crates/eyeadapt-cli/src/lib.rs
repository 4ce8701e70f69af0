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
mod frames;
mod info;
mod interrupt;
mod map;
mod plot;
mod scene;
mod sequence;
mod simulate;
mod stdout;
mod timing;
mod validate;
mod video;

pub use args::Cli;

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

/// Run one parsed command line. Touches no process-wide state, so it may run many times in one process: `--threads`
/// is left to [`main_with_args`] (here the work runs on the current global pool) and no Ctrl-C handler is installed.
/// As in the binary, a closed stdout pipe (`eyeadapt info | head`) ends the process quietly.
pub fn run(cli: &Cli) -> ExitCode {
    let failed = match &cli.command {
        args::Command::Map(a) => match map::run(a, cli.verbose, cli.overwrite) {
            Ok(n) => n,
            Err(e) => return failure(&e),
        },
        args::Command::Info(a) => match info::run(a) {
            Ok(n) => n,
            Err(e) => return failure(&e),
        },
        args::Command::Sequence(a) => {
            return report(
                sequence::run(a, cli.overwrite).map(|n| format!("wrote {n} frames to {}", a.output.display())),
            )
        }
        args::Command::Simulate(a) => {
            return report(
                simulate::run(a, cli.overwrite).map(|v| format!("wrote {} frames to {}", v.len(), a.output.display())),
            )
        }
        args::Command::Validate(args::ValidateCommand::Tvi(a)) => return report(validate::tvi(a, cli.overwrite)),
        args::Command::Validate(args::ValidateCommand::Curves(a)) => return report(validate::curves(a, cli.overwrite)),
    };
    if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

/// Print a command's summary (stdout) or its error (stderr, exit 1; 2 for a usage error).
fn report<T: std::fmt::Display>(result: anyhow::Result<T>) -> ExitCode {
    match result {
        Ok(summary) => {
            stdout::print(&format!("{}\n", summary.to_string().trim_end()));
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
    ExitCode::from(if map::is_usage(e) { 2 } else { 1 })
}
