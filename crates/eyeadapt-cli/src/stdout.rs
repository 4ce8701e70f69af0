//! Writing to stdout without a panic: `eyeadapt info ... | head` closes the pipe early, which `println!` would
//! turn into a panic.

use std::io::Write;

/// Write `text` to stdout. A closed pipe ends the program quietly (the reader wanted no more, as with `head`);
/// any other write error ends it with a message and exit code 1.
pub fn print(text: &str) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}
