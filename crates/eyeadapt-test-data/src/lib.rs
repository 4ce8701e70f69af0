//! Where the tests find their files. The full data is `../shared/data` beside the checkout (CI has it there); a
//! clone without it runs over the repository's small corpus `testdata/` (one file of each reader, codec and layout,
//! a few broken files, a short sequence: `testdata/SOURCES.md`). `EYEADAPT_TEST_DATA` chooses instead: `corpus` for
//! `testdata/`, or the path of a folder laid out as the full data.
//!
//! The corpus mirrors the full data's layout, and every corpus file but the derived ones (`testdata/SOURCES.md`) is
//! a copy of the full data's file of the same name, so a test that names a corpus file runs over either root. A test
//! that needs a file only the full data holds asks [`full`] and says so when it is not run. The float TIFF fixtures,
//! `testdata/tiff/`, are the corpus's alone: their tests read them from [`corpus`] whatever the root.
//!
//! A dev-dependency of every crate whose tests read files (not published).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The folder the tests read.
pub struct Root {
    /// Its path.
    pub dir: PathBuf,
    /// Whether it is the full data (anything but the repository's corpus).
    pub full: bool,
}

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The repository's corpus, `testdata/`, whatever the root.
pub fn corpus() -> PathBuf {
    workspace().join("testdata")
}

fn same(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Write a line to the test binary's stderr, past the harness's capture of `eprintln!`.
pub fn note(line: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// The data root; the first call says on stderr which it is.
pub fn root() -> &'static Root {
    static ROOT: OnceLock<Root> = OnceLock::new();
    ROOT.get_or_init(|| {
        let shared = workspace().join("../shared/data");
        let (dir, why) = match std::env::var_os("EYEADAPT_TEST_DATA") {
            Some(v) if v == "corpus" => (corpus(), "EYEADAPT_TEST_DATA=corpus"),
            Some(v) => (PathBuf::from(v), "EYEADAPT_TEST_DATA"),
            None if shared.is_dir() => (shared, "beside the checkout"),
            None => (corpus(), "../shared/data not found"),
        };
        assert!(dir.is_dir(), "the test data folder is missing: {} ({why})", dir.display());
        let full = !same(&dir, &corpus());
        let shown = dir.canonicalize().unwrap_or_else(|_| dir.clone());
        if full {
            note(&format!("test data: {} (full suite; {why})", shown.display()));
        } else {
            note(&format!("test data: {} (the repository's small corpus; {why})", shown.display()));
        }
        Root { dir, full }
    })
}

/// `rel` under the data root.
pub fn data(rel: &str) -> PathBuf {
    root().dir.join(rel)
}

/// Whether this is a CI run (`CI` set, as `.ci/run` and CI services do, and not `false` or `0`): there a test that
/// lacks what it needs fails instead of leaving its part out.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0")
}

/// The calling test cannot run its part `what` because `missing` is not here: in CI a failure, elsewhere a line on
/// stderr (the caller then leaves that part out).
pub fn unavailable(what: &str, missing: &str) {
    let thread = std::thread::current();
    let test = thread.name().unwrap_or("a test");
    assert!(!in_ci(), "{test}: {what} needs {missing}, which CI must have");
    note(&format!("{test}: not run over {what}: needs {missing}"));
}

/// Whether the root is the full data; if not, the calling test leaves `what` out ([`unavailable`]: a failure in CI,
/// unless `EYEADAPT_TEST_DATA=corpus` asked for the corpus).
pub fn full(what: &str) -> bool {
    let full = root().full;
    if !full {
        if std::env::var_os("EYEADAPT_TEST_DATA").is_some_and(|v| v == "corpus") {
            note(&format!("{what}: not run over the corpus (EYEADAPT_TEST_DATA=corpus)"));
        } else {
            unavailable(what, "the full data (../shared/data)");
        }
    }
    full
}

/// The paths of `corpus` (files every root holds) and, on the full data, of `full_only` too, under the root.
pub fn files(corpus: &[&str], full_only: &[&str]) -> Vec<(String, PathBuf)> {
    let mut names: Vec<&str> = corpus.to_vec();
    if !full_only.is_empty() && full(&full_only.join(", ")) {
        names.extend(full_only);
    }
    names.into_iter().map(|n| (n.to_string(), data(n))).collect()
}

/// Every file under `dir`, its subfolders' included, sorted.
pub fn all_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(all_files(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// Every file of the root's `stills/` (its `exr`, `exr_codecs` and `rgbe` folders), sorted.
pub fn stills() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = ["exr", "exr_codecs", "rgbe"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root().dir.join("stills").join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// [`stills`] without the codec copies of one photograph (`office_comp_*` but its DWAB/PIZ copy, `tahoe128_*` but
/// its ZIP copy): one of each picture, for the tests that compare pictures rather than readers.
pub fn distinct_stills() -> Vec<PathBuf> {
    let copy = |p: &Path| {
        let name = p.file_name().unwrap_or_default().to_string_lossy();
        (name.starts_with("office_comp_") && name != "office_comp_dwab_piz.exr")
            || (name.starts_with("tahoe128_") && name != "tahoe128_zip.exr")
    };
    stills().into_iter().filter(|p| !copy(p)).collect()
}
