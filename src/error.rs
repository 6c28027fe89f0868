//! Errors: one enum for every stage, whose messages name the file, line, key
//! or flag (ARCHITECTURE.md "Habits" 4). The library never panics, prints or
//! exits on bad input; it returns one of these.

use std::path::PathBuf;

/// Every way a render can fail. `Display` is one line that names where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong, from the OS.
        message: String,
    },
    /// The scene file is not valid TOML.
    #[error("{}: line {line}: invalid TOML: {message}", path.display())]
    Toml {
        /// The scene file.
        path: PathBuf,
        /// 1-based line of the syntax error.
        line: usize,
        /// The parser's message, on one line.
        message: String,
    },
    /// A scene key is unknown, has the wrong type or an invalid value.
    #[error("{}: `{key}`: {message}", path.display())]
    SceneKey {
        /// The scene file (or the .obj given instead of one).
        path: PathBuf,
        /// The dotted key, e.g. `camera.near` or `light[1].intensity`.
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// An OBJ or MTL file is malformed at a known line.
    #[error("{}: line {line}: {message}", path.display())]
    Parse {
        /// The model or material file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A model file is malformed as a whole (no line to name).
    #[error("{}: {message}", path.display())]
    Model {
        /// The model file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A command-line flag has an invalid value.
    #[error("{flag}: {message}")]
    Flag {
        /// The flag, e.g. `--width`.
        flag: String,
        /// What is wrong with it.
        message: String,
    },
    /// Encoding the image failed.
    #[error("{}: cannot encode PNG: {message}", path.display())]
    Encode {
        /// The output file.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// The preview window could not be opened or failed.
    #[error("window: {0}")]
    Window(String),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, err: &std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            message: err.to_string(),
        }
    }
}

/// Reads a whole input file (scene, OBJ, MTL): only a regular file (a
/// symbolic link is followed). A folder, a FIFO or a device such as
/// `/dev/zero` is refused before it is opened, so that reading it can
/// neither block nor fill memory.
pub fn read_input(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    check_input(path)?;
    std::fs::read(path)
}

/// Whether `path` can be read by [`read_input`]: the error (from the OS, or
/// `not a regular file (...)`) if not.
pub fn check_input(path: &std::path::Path) -> std::io::Result<()> {
    match not_a_file(&std::fs::metadata(path)?) {
        None => Ok(()),
        Some(kind) => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("not a regular file ({kind})"),
        )),
    }
}

/// What a path that is not a regular file is, or `None` for a file.
pub fn not_a_file(meta: &std::fs::Metadata) -> Option<&'static str> {
    if meta.is_file() {
        None
    } else if meta.is_dir() {
        Some("a folder")
    } else {
        Some("a device, FIFO or socket")
    }
}

/// One warning (a fallback the contract allows, such as a missing MTL file);
/// the caller decides how to show it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning(pub String);

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
