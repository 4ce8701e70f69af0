//! `eyeadapt`: the command-line tool; everything lives in the library (`src/lib.rs`).

fn main() -> std::process::ExitCode {
    eyeadapt_cli::main_with_args(std::env::args_os())
}
