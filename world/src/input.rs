//! The files tether reads that a person hands it (scenario and sweep files): regular files
//! of at most [`MAX_INPUT_BYTES`], read with that bound, so that a device (`/dev/zero`), a
//! FIFO or a huge file is refused at once, named, instead of read until memory runs out.

use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The most bytes a scenario or sweep file may have: 4 MiB, far above any real one (a path
/// of 10,000 turns is some 400 KB).
pub const MAX_INPUT_BYTES: u64 = 4 << 20;

/// Why an input file cannot be read.
#[derive(Debug, Error)]
pub enum InputError {
    /// It is not a regular file.
    #[error("{}: is {kind}, not a regular file", path.display())]
    NotRegular {
        /// The path.
        path: PathBuf,
        /// What it is.
        kind: &'static str,
    },
    /// It is larger than [`MAX_INPUT_BYTES`].
    #[error("{}: more than {MAX_INPUT_BYTES} bytes, the most a scenario or sweep file may have", path.display())]
    TooLarge {
        /// The path.
        path: PathBuf,
    },
    /// It cannot be read (missing, not allowed, not UTF-8).
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// The text of the input file `path`, checked as the module says.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    let io = |source| InputError::Io {
        path: path.to_path_buf(),
        source,
    };
    // without blocking: opening a FIFO to read waits for a writer (reading a regular file is
    // the same either way)
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.file_type().is_file() {
        return Err(InputError::NotRegular {
            path: path.to_path_buf(),
            kind: crate::output::kind_of(&meta),
        });
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    let mut text = String::new();
    // bounded even if the file grows while it is read
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_folders_and_huge_files_are_refused_by_name() {
        let e = read_text(Path::new("/dev/zero")).unwrap_err().to_string();
        assert_eq!(e, "/dev/zero: is a character device, not a regular file");
        let e = read_text(Path::new("/tmp")).unwrap_err().to_string();
        assert!(e.contains("is a folder"), "{e}");
        let big = std::env::temp_dir().join(format!("tether-big-{}.toml", std::process::id()));
        std::fs::write(&big, vec![b'#'; MAX_INPUT_BYTES as usize + 1]).unwrap();
        let e = read_text(&big).unwrap_err().to_string();
        assert!(e.contains("more than 4194304 bytes"), "{e}");
        std::fs::write(&big, b"name = \"x\"\n").unwrap();
        assert_eq!(read_text(&big).unwrap(), "name = \"x\"\n");
        std::fs::remove_file(&big).unwrap();
        let e = read_text(Path::new("no-such.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("no-such.toml: cannot read: "), "{e}");
    }
}
