//! The files tether writes, and the checks made before anything is written.
//!
//! - A path that is not a regular file (a device, a FIFO, a socket, a folder, a symlink) is
//!   refused, named and never touched ([`check_file`]): tether never writes into, blocks
//!   on, or deletes a file it did not make.
//! - A file written whole (`world.json`, `summary.json`, the plots, `viewer.html`,
//!   `problems.jsonl`, `--trace`, `--mcap`, a sweep's copy of its file) is written beside its
//!   target and renamed into place ([`AtomicFile`], [`write_file`]): a reader sees the old
//!   file or the new one, never half of one, and a failed write leaves the target as it was.
//!   The records a run streams step by step (`trajectory.csv`, `events.jsonl`, ...) are
//!   written in place, in a folder the run made or was given empty, so that what a crash
//!   leaves is readable up to its last step.
//! - A replay never writes into the run it reads ([`refuse_replay_into`]), and `--trace` and
//!   `--mcap` may not name a file inside the run folder ([`refuse_inside`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

/// Why an output path is refused.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The path cannot be made absolute.
    #[error("{}: {source}", path.display())]
    Absolute {
        /// The path.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A replay would write into the run it reads.
    #[error("replay --out {}: {relation} ({}); give another folder (--force does not lift this)", out.display(), source_dir.display())]
    IntoReplayed {
        /// The folder asked for.
        out: PathBuf,
        /// The run being replayed, resolved.
        source_dir: PathBuf,
        /// How the two are related.
        relation: &'static str,
    },
    /// An output file that cannot be written.
    #[error("{flag} {}: cannot write: {source}", path.display())]
    NotWritable {
        /// The flag that named it.
        flag: String,
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A path that is not a regular file: refused, never touched.
    #[error("{flag} {}: is {kind}, not a regular file: refused (tether writes only regular files, and never deletes what it did not make)", path.display())]
    NotRegular {
        /// The flag that named it.
        flag: String,
        /// The path.
        path: PathBuf,
        /// What it is: `a character device`, `a FIFO`, ...
        kind: &'static str,
    },
    /// An output file inside the run folder, where it could overwrite a record.
    #[error("{flag} {}: lies inside the run folder {}; write it elsewhere", path.display(), dir.display())]
    InsideRun {
        /// The flag that named it.
        flag: String,
        /// The file.
        path: PathBuf,
        /// The run folder.
        dir: PathBuf,
    },
}

/// What a path that exists is, when it is not a regular file.
fn not_regular(meta: &std::fs::Metadata) -> Option<&'static str> {
    (!meta.file_type().is_file()).then(|| kind_of(meta))
}

/// What a path is, in words: `a regular file`, `a folder`, `a character device`, ...
pub fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_file() {
        "a regular file"
    } else if t.is_symlink() {
        "a symlink"
    } else if t.is_dir() {
        "a folder"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

/// Refuses `path` (named by `flag` in the error) when it exists and is not a regular file
/// (the link itself is looked at, not what it points to); touches nothing.
pub fn check_file(flag: &str, path: &Path) -> Result<(), OutputError> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) => match not_regular(&meta) {
            None => Ok(()),
            Some(kind) => Err(OutputError::NotRegular {
                flag: flag.to_string(),
                path: path.to_path_buf(),
                kind,
            }),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(OutputError::NotWritable {
            flag: flag.to_string(),
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// Refuses an output file `path` (named by `flag`) that lies inside the run folder `dir`.
pub fn refuse_inside(flag: &str, path: &Path, dir: &Path) -> Result<(), OutputError> {
    let (p, d) = (resolved(path)?, resolved(dir)?);
    if p.starts_with(&d) {
        return Err(OutputError::InsideRun {
            flag: flag.to_string(),
            path: path.to_path_buf(),
            dir: dir.to_path_buf(),
        });
    }
    Ok(())
}

/// A file being written beside its target (`.<name>.<pid>.<k>.tmp` in the same folder,
/// created exclusively, mode 0666 less the umask), renamed over the target by
/// [`AtomicFile::commit`]; dropped uncommitted, it is removed and the target is left as it
/// was.
pub struct AtomicFile {
    flag: String,
    target: PathBuf,
    temp: PathBuf,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `target` (named by `flag` in errors): refused when it exists and is
    /// not a regular file.
    pub fn create(flag: &str, target: &Path) -> Result<Self, OutputError> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        check_file(flag, target)?;
        let fail = |source| OutputError::NotWritable {
            flag: flag.to_string(),
            path: target.to_path_buf(),
            source,
        };
        let name = target
            .file_name()
            .ok_or_else(|| fail(std::io::Error::other("names no file")))?;
        let temp = target.with_file_name(format!(
            ".{}.{}.{}.tmp",
            name.to_string_lossy(),
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o666)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&temp)
            .map_err(fail)?;
        Ok(Self {
            flag: flag.to_string(),
            target: target.to_path_buf(),
            temp,
            out: Some(BufWriter::new(file)),
        })
    }

    /// Where to write.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.out.as_mut().expect("an uncommitted file")
    }

    /// The error of a write to this file.
    pub fn error(&self, source: std::io::Error) -> OutputError {
        OutputError::NotWritable {
            flag: self.flag.clone(),
            path: self.target.clone(),
            source,
        }
    }

    /// Flushes the file and renames it over its target (checked again: a regular file or
    /// none).
    pub fn commit(mut self) -> Result<(), OutputError> {
        let out = self.out.take().expect("an uncommitted file");
        out.into_inner()
            .map_err(|e| e.into_error())
            .map_err(|e| self.error(e))?;
        check_file(&self.flag, &self.target)?;
        std::fs::rename(&self.temp, &self.target).map_err(|e| self.error(e))
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.is_some() || self.temp.exists() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Writes `bytes` to `path` (named by `flag` in errors) whole, through an [`AtomicFile`].
pub fn write_file(flag: &str, path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut f = AtomicFile::create(flag, path)?;
    f.writer().write_all(bytes).map_err(|e| f.error(e))?;
    f.commit()
}

/// `path` as the file system will find it: absolute, with every symlink, `.` and `..` of its
/// existing part resolved, and the rest (not yet created) appended with `.` and `..` taken
/// lexically.
pub fn resolved(path: &Path) -> Result<PathBuf, OutputError> {
    let absolute = std::path::absolute(path).map_err(|source| OutputError::Absolute {
        path: path.to_path_buf(),
        source,
    })?;
    let mut existing = absolute.as_path();
    let mut rest: Vec<Component> = Vec::new();
    let base = loop {
        if let Ok(real) = std::fs::canonicalize(existing) {
            break real;
        }
        let (Some(parent), Some(last)) = (existing.parent(), existing.components().next_back())
        else {
            break PathBuf::from("/");
        };
        rest.push(last);
        existing = parent;
    };
    let mut out = base;
    for c in rest.into_iter().rev() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    Ok(out)
}

/// Refuses a replay of `source` into `out` when `out` is `source` itself (through a symlink,
/// `..`, `latest` or any other spelling), a folder inside it, or a folder holding it: the
/// replay would overwrite or mix with what it reads. `--force` does not lift this.
pub fn refuse_replay_into(source: &Path, out: &Path) -> Result<(), OutputError> {
    let (s, o) = (resolved(source)?, resolved(out)?);
    let relation = if s == o {
        "is the run being replayed"
    } else if o.starts_with(&s) {
        "lies inside the run being replayed"
    } else if s.starts_with(&o) {
        "holds the run being replayed"
    } else {
        return Ok(());
    };
    Err(OutputError::IntoReplayed {
        out: out.to_path_buf(),
        source_dir: s,
        relation,
    })
}

/// Checks that the file `path` (`--trace`, `--mcap`) can be written, without changing it:
/// it must be a regular file or none, in a folder where a file can be made beside it (one is
/// made and removed again).
pub fn writable_file(flag: &str, path: &Path) -> Result<(), OutputError> {
    AtomicFile::create(flag, path).map(drop)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tether-guard-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("runs/001")).unwrap();
        std::os::unix::fs::symlink("001", d.join("runs/latest")).unwrap();
        d
    }

    #[test]
    fn every_spelling_of_the_replayed_folder_is_refused() {
        let d = temp("replay");
        let src = d.join("runs/001");
        for out in [
            src.clone(),
            d.join("runs/latest"),
            d.join("runs/001/../001"),
            d.join("runs/./001/"),
            d.join("runs/001/sub"),
            d.join("runs/latest/new/deeper"),
            d.join("runs"),
            d.clone(),
        ] {
            let e = refuse_replay_into(&src, &out).unwrap_err().to_string();
            assert!(e.starts_with("replay --out "), "{e}");
            assert!(e.contains("the run being replayed"), "{e}");
        }
        // through the symlink on the source side too
        assert!(refuse_replay_into(&d.join("runs/latest"), &src).is_err());
        for fine in [
            d.join("runs/001-replay"),
            d.join("runs/002"),
            d.join("other/x"),
        ] {
            assert!(
                refuse_replay_into(&src, &fine).is_ok(),
                "{}",
                fine.display()
            );
        }
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn an_output_file_is_proved_writable_and_left_as_it_was() {
        let d = temp("write");
        let new = d.join("trace.json");
        writable_file("--trace", &new).unwrap();
        assert!(!new.exists(), "the probe removes what it created");
        std::fs::write(&new, "keep").unwrap();
        writable_file("--trace", &new).unwrap();
        assert_eq!(std::fs::read_to_string(&new).unwrap(), "keep");
        let e = writable_file("--trace", &d.join("missing/trace.json"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--trace ") && e.contains("cannot write"),
            "{e}"
        );
        let e = writable_file("--trace", &d.join("runs"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("is a folder"), "{e}");
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_fifo_or_a_symlink_is_refused_untouched_and_a_write_replaces_a_file_whole() {
        let d = temp("atomic");
        let fifo = d.join("fifo");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: mkfifo on a NUL-terminated path of our own folder.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
        let link = d.join("link");
        std::os::unix::fs::symlink(d.join("runs/001"), &link).unwrap();
        for (path, kind) in [(&fifo, "a FIFO"), (&link, "a symlink")] {
            // (a FIFO opened for writing would block: it is never opened)
            let e = write_file("--mcap", path, b"x").unwrap_err().to_string();
            assert!(e.contains(&format!("is {kind}, not a regular file")), "{e}");
            let e = writable_file("--mcap", path).unwrap_err().to_string();
            assert!(e.contains(kind), "{e}");
            assert!(std::fs::symlink_metadata(path).is_ok(), "{kind} stays");
        }
        let file = d.join("out.json");
        std::fs::write(&file, "old").unwrap();
        write_file("--trace", &file, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "new");
        // a file abandoned before its commit leaves the target as it was, and no temporary
        let mut f = AtomicFile::create("--trace", &file).unwrap();
        f.writer().write_all(b"half").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "new");
        let names: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(!names.iter().any(|n| n.ends_with(".tmp")), "{names:?}");
        // an output inside the run folder is refused
        let e = refuse_inside(
            "--trace",
            &d.join("runs/001/trajectory.csv"),
            &d.join("runs/latest"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("inside the run folder"), "{e}");
        assert!(refuse_inside("--trace", &d.join("trace.json"), &d.join("runs/001")).is_ok());
        std::fs::remove_dir_all(d).unwrap();
    }
}
