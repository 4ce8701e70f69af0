//! Errors of the crates as Python exceptions: the caller's mistakes (options, parameters, a part or layer the file
//! does not have, an output that exists without `overwrite`) are `ValueError`; a file that cannot be read or written
//! is `OSError`, its message naming the file (`FileNotFoundError` and the like, with `filename` set where the reader
//! said which file and the system why); anything else `RuntimeError`.

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// The exception for an error of the command-line library or the readers.
pub fn to_py(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    if eyeadapt_cli::is_usage(&e) || e.chain().any(|c| c.is::<eyeadapt_model::ModelError>()) {
        return PyValueError::new_err(message);
    }
    if let Some(file) = e.chain().find_map(|c| c.downcast_ref::<eyeadapt_io::Error>()) {
        if let eyeadapt_io::FileErrorKind::Io(io) = &file.kind {
            if let Some(errno) = io.raw_os_error() {
                // (errno, strerror, filename): Python picks the subclass, FileNotFoundError for ENOENT, and words
                // it as its own errors are worded.
                let text = io.to_string();
                let strerror = text.split(" (os error").next().unwrap_or(&text).to_string();
                return PyOSError::new_err((errno, strerror, file.path.display().to_string()));
            }
        }
        // The message begins with the file's name.
        return PyOSError::new_err(message);
    }
    // A file the commands write themselves (a video, its temporary file): the system's error.
    if let Some(io) = e.chain().find_map(|c| c.downcast_ref::<std::io::Error>()) {
        return match io.raw_os_error() {
            Some(errno) => PyOSError::new_err((errno, message)),
            None => PyOSError::new_err(message),
        };
    }
    PyRuntimeError::new_err(message)
}

/// A model error (an invalid parameter) as `ValueError`.
pub fn model(e: eyeadapt_model::ModelError) -> PyErr {
    PyValueError::new_err(e.to_string())
}
