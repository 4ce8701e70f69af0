//! Usage errors (exit code 2, before anything is written) and the words for failed files, shared by the commands.

use std::path::Path;

/// A usage error: reported with exit code 2, before anything is written.
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// Refuse, before anything is written, to replace outputs that exist unless `overwrite` is set.
pub fn refuse_existing<'a>(
    outputs: impl IntoIterator<Item = &'a Path>,
    overwrite: bool,
) -> std::result::Result<(), Usage> {
    if overwrite {
        return Ok(());
    }
    let existing: Vec<&Path> = outputs.into_iter().filter(|p| p.exists()).collect();
    match existing.as_slice() {
        [] => Ok(()),
        [one] => Err(Usage(format!("{}: exists (give --overwrite to replace it)", one.display()))),
        [first, rest @ ..] => Err(Usage(format!(
            "{} and {} more outputs exist (give --overwrite to replace them)",
            first.display(),
            rest.len()
        ))),
    }
}

/// Refuse, before anything is written, outputs whose folder does not exist, unless it lies within one of `filled`,
/// the folders this command is told to fill (which it creates). One rule for every command: a folder the user names
/// as a folder (`--out-dir`, the `-o` of `simulate` and `validate`, the folder of `sequence`'s frame pattern) is
/// created with its parents; the folder of an output file is not, so a typo never makes folders.
pub fn refuse_missing_folders<'a>(
    outputs: impl IntoIterator<Item = &'a Path>,
    filled: &[&Path],
) -> std::result::Result<(), Usage> {
    for output in outputs {
        let folder = output.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        if folder.is_dir() || filled.iter().any(|f| folder.starts_with(f)) {
            continue;
        }
        return Err(Usage(format!(
            "{}: the folder {} does not exist (eyeadapt creates the folders it is told to fill, not the folder of an \
             output file)",
            output.display(),
            folder.display()
        )));
    }
    Ok(())
}

/// Whether an error is the user's to fix in the command line (exit 2): a part or view the file does not have.
pub fn is_usage(e: &anyhow::Error) -> bool {
    e.is::<Usage>()
        || e.chain().any(|c| {
            c.downcast_ref::<eyeadapt_io::Error>()
                .is_some_and(|io| matches!(io.kind, eyeadapt_io::FileErrorKind::NoSuchSelection(_)))
        })
}

/// "; 2 failed: a.exr, b.hdr" (empty when none failed).
pub fn failures(failed: &[&Path]) -> String {
    if failed.is_empty() {
        return String::new();
    }
    let names: Vec<String> = failed.iter().map(|p| p.display().to_string()).collect();
    format!("; {} failed: {}", failed.len(), names.join(", "))
}
