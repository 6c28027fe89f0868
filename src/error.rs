//! Errors: one enum for every stage, whose messages name the file, line, key
//! or flag (ARCHITECTURE.md "Habits" 4). The library never panics, prints or
//! exits on bad input; it returns one of these.
//!
//! Messages quote the input (a token, a key, a file name); every control
//! character in them (an ESC that would recolour the terminal, a carriage
//! return that would overwrite the line) is shown escaped, as `\u{1b}`, by
//! the one `Display` of [`Error`] and [`Warning`].

use std::fmt::{self, Write as _};
use std::path::PathBuf;

/// Every way a render can fail. `Display` is one line that names where.
#[derive(Debug)]
pub enum Error {
    /// A file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong, from the OS.
        message: String,
    },
    /// The scene file is not valid TOML.
    Toml {
        /// The scene file.
        path: PathBuf,
        /// 1-based line of the syntax error.
        line: usize,
        /// The parser's message, on one line.
        message: String,
    },
    /// A scene key is unknown, has the wrong type or an invalid value.
    SceneKey {
        /// The scene file (or the .obj given instead of one).
        path: PathBuf,
        /// The dotted key, e.g. `camera.near` or `light[1].intensity`.
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// An OBJ or MTL file is malformed at a known line.
    Parse {
        /// The model or material file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A model file is malformed as a whole (no line to name).
    Model {
        /// The model file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A command-line flag has an invalid value.
    Flag {
        /// The flag, e.g. `--width`.
        flag: String,
        /// What is wrong with it.
        message: String,
    },
    /// Encoding the image failed.
    Encode {
        /// The output file.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// The preview window could not be opened or failed.
    Window(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = Escaped(f);
        match self {
            Error::Io { path, message } | Error::Model { path, message } => {
                write!(out, "{}: {message}", path.display())
            }
            Error::Toml {
                path,
                line,
                message,
            } => write!(
                out,
                "{}: line {line}: invalid TOML: {message}",
                path.display()
            ),
            Error::SceneKey { path, key, message } => {
                write!(out, "{}: `{key}`: {message}", path.display())
            }
            Error::Parse {
                path,
                line,
                message,
            } => write!(out, "{}: line {line}: {message}", path.display()),
            Error::Flag { flag, message } => write!(out, "{flag}: {message}"),
            Error::Encode { path, message } => {
                write!(out, "{}: cannot encode PNG: {message}", path.display())
            }
            Error::Window(message) => write!(out, "window: {message}"),
        }
    }
}

impl std::error::Error for Error {}

/// A writer into a formatter that shows each control character
/// (`char::is_control`) as its escape, `\u{1b}`, so that bytes quoted from
/// an input file cannot drive the terminal the message is printed on.
struct Escaped<'a, 'b>(&'a mut fmt::Formatter<'b>);

impl fmt::Write for Escaped<'_, '_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        if !s.contains(char::is_control) {
            return self.0.write_str(s);
        }
        for c in s.chars() {
            if c.is_control() {
                write!(self.0, "{}", c.escape_unicode())?;
            } else {
                self.0.write_char(c)?;
            }
        }
        Ok(())
    }
}

/// A path as messages show it: [`std::path::Path::display`] with each control
/// character escaped, as [`Error`]'s messages show names (a file named
/// with an escape sequence cannot drive the terminal).
pub fn shown(path: &std::path::Path) -> Shown<'_> {
    Shown(path)
}

/// See [`shown`].
pub struct Shown<'a>(&'a std::path::Path);

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(Escaped(f), "{}", self.0.display())
    }
}

/// Text as messages show it: each control character escaped (see
/// [`shown`]).
pub fn shown_text(text: &str) -> ShownText<'_> {
    ShownText(text)
}

/// See [`shown_text`].
pub struct ShownText<'a>(&'a str);

impl fmt::Display for ShownText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Write::write_str(&mut Escaped(f), self.0)
    }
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

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Escaped(f).write_str(&self.0)
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::mesh::Mesh;
    use crate::scene::{Material, Scene};

    fn obj(text: &str) -> crate::error::Result<Mesh> {
        Mesh::parse(
            text,
            Path::new("m.obj"),
            &Material::MODEL_DEFAULT,
            &mut |_| Err("missing".into()),
        )
    }

    /// Control bytes quoted from an input (an ANSI colour sequence, a
    /// carriage return, a bell) are shown escaped in errors and warnings,
    /// which still name the file and the line or key.
    #[test]
    fn quoted_control_characters_are_escaped() {
        let got = obj("v 0 0 0\nv 1 \x1b[31mRED\x1b[0m 0\n")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(!got.contains(char::is_control), "{got:?}");
        assert!(
            got.starts_with("m.obj: line 2: `v`: cannot parse `\\u{1b}[31mRED\\u{1b}[0m`"),
            "{got:?}"
        );

        let m = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\rb\x07\nf 1 2 3\n").unwrap();
        let shown: Vec<String> = m.warnings.iter().map(ToString::to_string).collect();
        assert!(
            shown.iter().any(|w| w.contains("`a\\u{d}b\\u{7}`")),
            "{shown:?}"
        );
        assert!(shown.iter().all(|w| !w.contains(char::is_control)));

        for (toml, want) in [
            (
                "shading = \"\\u001b[2J\"",
                "scene.toml: `shading`: expected flat, faceted, gouraud or phong, got \"\\u{1b}[2J\"",
            ),
            ("\"a\\u0007\" = 1", "scene.toml: `a\\u{7}`: unknown key"),
        ] {
            let got = Scene::parse(toml, Path::new("scene.toml"), Path::new(""))
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(
                !got.contains(char::is_control) && got.starts_with(want),
                "{toml:?} gave {got:?}"
            );
        }
    }
}
