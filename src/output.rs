//! Output: PNG files through `image` (PNG only), written to a temporary
//! file beside the target and renamed, so a failure never leaves a partial
//! image behind (a device or FIFO as the target is written directly).

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::frame::Frame;

/// Encodes `frame` as an 8-bit RGB PNG.
pub fn encode_png(frame: &Frame) -> std::result::Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut bytes);
    image::ImageEncoder::write_image(
        encoder,
        &frame.rgb,
        frame.width,
        frame.height,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// Writes `frame` to `path` as PNG, atomically: through a temporary file
/// renamed over `path`. A `path` that exists and is not a regular file
/// (`/dev/null`, `/dev/stdout`, a FIFO) is written into directly instead:
/// renaming over it would replace the device with a file (as root, a
/// `-o /dev/null` replaced the system's `/dev/null`).
pub fn write_png(frame: &Frame, path: &Path) -> Result<()> {
    let bytes = encode_png(frame).map_err(|message| Error::Encode {
        path: path.to_path_buf(),
        message,
    })?;
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err(Error::Io {
                path: path.to_path_buf(),
                message: "is a folder, not a file".into(),
            });
        }
        if crate::error::not_a_file(&meta).is_some() {
            return std::fs::write(path, &bytes).map_err(|e| Error::io(path, &e));
        }
    }
    // A short name of its own, not the target's name with a suffix: a
    // target name near the 255-byte limit would make that one too long.
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = path.with_file_name(format!(".scanline-{}-{n}.tmp", std::process::id()));
    if let Err(e) = std::fs::write(&tmp, &bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, &e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, &e)
    })
}

/// Refuses to write the image over a file it is made from (`render
/// model.obj -o model.obj` would replace the model with a PNG): an error
/// naming `--output` when `output` exists and is, canonicalised, the same
/// path as one of `inputs` (the scene or model given, its models and MTL
/// files). An output that does not exist yet cannot be an input.
pub fn check_not_an_input(output: &Path, inputs: &[PathBuf]) -> Result<()> {
    let Ok(out) = std::fs::canonicalize(output) else {
        return Ok(());
    };
    match inputs
        .iter()
        .find(|i| std::fs::canonicalize(i).is_ok_and(|i| i == out))
    {
        None => Ok(()),
        Some(input) => Err(Error::Flag {
            flag: "--output".into(),
            message: format!(
                "refusing to write the image to {}: it is {}, an input of this render",
                output.display(),
                input.display()
            ),
        }),
    }
}

/// Makes the folder `dir` (and its parents) for the files of `flag`, or
/// says why not, naming the flag: a file where the folder should be is
/// said to be one (`create_dir_all` says only "File exists").
pub fn make_folder(flag: &str, dir: &Path) -> Result<()> {
    let message = if dir.is_file() {
        format!("{} is a file, not a folder", dir.display())
    } else {
        match std::fs::create_dir_all(dir) {
            Ok(()) => return Ok(()),
            Err(e) => format!("cannot make the folder {}: {e}", dir.display()),
        }
    };
    Err(Error::Flag {
        flag: flag.into(),
        message,
    })
}

/// Checks, before a render, that its image can be written to `output`:
/// the name does not end in a path separator (a folder), and the folder it
/// goes into exists. So a long render is not lost to a typo, and the
/// message names the flag and the missing folder (writing would say only
/// "No such file or directory" or "Not a directory").
pub fn check_output_folder(flag: &str, output: &Path) -> Result<()> {
    let text = output.as_os_str().to_string_lossy();
    let folder = output
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let message = if output.is_dir() {
        format!(
            "{} is a folder; give a file name such as image.png",
            output.display()
        )
    } else if text.ends_with('/') || text.ends_with(std::path::MAIN_SEPARATOR) {
        format!(
            "{} names a folder; give a file name such as image.png",
            output.display()
        )
    } else if !folder.exists() {
        format!("the folder {} does not exist", folder.display())
    } else if !folder.is_dir() {
        format!("{} is not a folder", folder.display())
    } else {
        return Ok(());
    };
    Err(Error::Flag {
        flag: flag.into(),
        message,
    })
}

/// Reads a PNG back as a frame (for tests and comparisons).
pub fn read_png(path: &Path) -> Result<Frame> {
    let img = image::open(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let rgb = img.to_rgb8();
    Ok(Frame {
        width: rgb.width(),
        height: rgb.height(),
        rgb: rgb.into_raw(),
    })
}
