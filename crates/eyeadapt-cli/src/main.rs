//! `eyeadapt`: the command-line tool. Parses arguments, calls the libraries, maps errors to exit codes
//! (0 all done, 1 some files failed, 2 usage).

mod args;
mod info;
mod map;
mod scene;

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
    if let Some(n) = cli.threads {
        if n == 0 || rayon::ThreadPoolBuilder::new().num_threads(n).build_global().is_err() {
            eprintln!("error: --threads must be at least 1");
            return ExitCode::from(2);
        }
    }
    let failed = match &cli.command {
        args::Command::Map(a) => match map::run(a, cli.verbose) {
            Ok(n) => n,
            Err(e) => {
                eprintln!("error: {e:#}");
                return ExitCode::from(if e.is::<map::Usage>() { 2 } else { 1 });
            }
        },
        args::Command::Info(a) => info::run(a),
    };
    if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
