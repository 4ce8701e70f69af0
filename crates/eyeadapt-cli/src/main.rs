//! `eyeadapt`: the command-line tool. Parses arguments, calls the libraries, maps errors to exit codes
//! (0 all done, 1 some files failed, 2 usage).

mod args;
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

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match args::Cli::try_parse() {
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
    let failed = match &cli.command {
        args::Command::Map(a) => match map::run(a, cli.verbose, cli.overwrite) {
            Ok(n) => n,
            Err(e) => return failure(&e),
        },
        args::Command::Info(a) => info::run(a),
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
    ExitCode::from(if e.is::<map::Usage>() { 2 } else { 1 })
}
