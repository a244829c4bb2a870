//! The files tether writes, checked before anything is written: a replay never writes into
//! the run it reads, and every output file can be written.

use std::path::{Component, Path, PathBuf};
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

/// Checks that the file `path` (`--trace`) can be written, without changing it: an existing
/// file is opened for writing and left as it is, a new one is created and removed again.
pub fn writable_file(flag: &str, path: &Path) -> Result<(), OutputError> {
    let fail = |source: std::io::Error| OutputError::NotWritable {
        flag: flag.to_string(),
        path: path.to_path_buf(),
        source,
    };
    if path.is_dir() {
        return Err(fail(std::io::Error::other("is a folder")));
    }
    if path.exists() {
        std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(fail)?;
    } else {
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(fail)?;
        std::fs::remove_file(path).map_err(fail)?;
    }
    Ok(())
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
}
