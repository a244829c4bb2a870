//! A run's files private to the user who runs it.
//!
//! iceoryx2 trusts every process of the same user. It makes its shared-memory files 0600,
//! with one exception, and puts its other files under one root path shared by every user
//! (`/tmp/iceoryx2/`, folders 0750). tether adds three things, so that another user can
//! neither read, write nor block a run:
//!
//! - every run's iceoryx2 prefix holds the user's id (`tether_<uid>_<run>_`, see
//!   [`super::names::prefix`]), so two users' runs never share a name, even under the same
//!   `--run`;
//! - the root path is the user's own folder `/tmp/tether-<uid>/`, created 0700
//!   ([`ensure_root`]); one that another user owns is refused, one of ours that is open to
//!   others is closed to 0700;
//! - iceoryx2's `ipc::Service` makes a `…global_mgmt` segment 0666 whatever the umask;
//!   tether's own service type ([`super::service::Ipc`]) makes none at all. [`seal`]
//!   still sets any shared-memory file of the prefix that others may open to 0600 once the
//!   node exists, and [`check_shared`] refuses, before a node is made, a file of the
//!   prefix that another user owns (one planted to block or to corrupt the run).

use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Where POSIX shared memory lives: iceoryx2's segments, whatever its root path.
pub const SHM: &str = "/dev/shm";

/// A folder or file of a run that is not private to its user.
#[derive(Debug, Error)]
pub enum PrivateError {
    /// The root folder could not be made.
    #[error("{}: cannot create the run folder of this user: {source}", path.display())]
    Create {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The root path is a symlink or a file, not a folder.
    #[error("{}: is not a folder (a symlink or a file is refused); remove it", path.display())]
    NotAFolder {
        /// The path.
        path: PathBuf,
    },
    /// A file or folder of this user's runs belongs to another user.
    #[error("{}: owned by uid {owner}, not by this user (uid {uid}); another user made it, so it is not used: remove it as root, or use another --run", path.display())]
    Foreign {
        /// The file or folder.
        path: PathBuf,
        /// Its owner.
        owner: u32,
        /// This process's effective user.
        uid: u32,
    },
    /// The mode of a file of ours could not be set.
    #[error("{}: cannot make it private (chmod): {source}", path.display())]
    Seal {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// This process's effective user id.
pub fn uid() -> u32 {
    // SAFETY: geteuid takes nothing and cannot fail.
    unsafe { libc::geteuid() }
}

/// The root path of this user's runs: `/tmp/tether-<uid>/` (with its trailing slash, as
/// iceoryx2 takes it).
pub fn root() -> PathBuf {
    PathBuf::from(format!("/tmp/tether-{}/", uid()))
}

/// Makes sure [`root`] is a folder of this user's, mode 0700: creates it, or closes one of
/// ours that is open to others. Refuses a symlink (whatever it points at), a file, or a
/// folder of another user.
pub fn ensure_root() -> Result<PathBuf, PrivateError> {
    ensure_root_in(Path::new("/tmp")).map(|_| root())
}

/// [`ensure_root`] for the folder `tether-<uid>` in `base`; returns it (no trailing slash).
pub fn ensure_root_in(base: &Path) -> Result<PathBuf, PrivateError> {
    let path = base.join(format!("tether-{}", uid()));
    match std::fs::DirBuilder::new().mode(0o700).create(&path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(source) => return Err(PrivateError::Create { path, source }),
    }
    // not followed (and no trailing slash, which would make lstat follow it): a symlink
    // another user planted would lead our files, and our chmod, elsewhere
    let meta = std::fs::symlink_metadata(&path).map_err(|source| PrivateError::Create {
        path: path.clone(),
        source,
    })?;
    if !meta.is_dir() {
        return Err(PrivateError::NotAFolder { path });
    }
    if meta.uid() != uid() {
        return Err(PrivateError::Foreign {
            owner: meta.uid(),
            uid: uid(),
            path,
        });
    }
    if meta.mode() & 0o077 != 0 {
        chmod(&path, 0o700)?;
    }
    Ok(path)
}

fn chmod(path: &Path, mode: u32) -> Result<(), PrivateError> {
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).map_err(|source| {
        PrivateError::Seal {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// The shared-memory files whose names start with `prefix`, with their metadata.
fn shared_files(prefix: &str) -> Vec<(PathBuf, std::fs::Metadata)> {
    let Ok(entries) = std::fs::read_dir(SHM) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .filter_map(|e| Some((e.path(), std::fs::symlink_metadata(e.path()).ok()?)))
        .collect()
}

/// Refuses to go on when a shared-memory file of `prefix` belongs to another user: a file
/// planted there would block the run or feed it garbage.
pub fn check_shared(prefix: &str) -> Result<(), PrivateError> {
    let me = uid();
    match shared_files(prefix)
        .into_iter()
        .find(|(_, m)| m.uid() != me)
    {
        Some((path, m)) => Err(PrivateError::Foreign {
            path,
            owner: m.uid(),
            uid: me,
        }),
        None => Ok(()),
    }
}

/// Sets every shared-memory file of `prefix` that this user owns and that others may open
/// to 0600 (none is made so today: a guard should iceoryx2 make one).
pub fn seal(prefix: &str) -> Result<(), PrivateError> {
    let me = uid();
    for (path, m) in shared_files(prefix) {
        if m.uid() == me && m.mode() & 0o077 != 0 && m.is_file() {
            chmod(&path, 0o600)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_root_is_this_users_and_private() {
        let root = ensure_root().unwrap();
        assert_eq!(root, PathBuf::from(format!("/tmp/tether-{}/", uid())));
        // a symlink at the root path is refused whatever it points at, and its target is
        // left as it was
        let base = std::env::temp_dir().join(format!("tether-rootlink-{}", std::process::id()));
        let target = base.join("victim");
        std::fs::create_dir_all(&target).unwrap();
        chmod(&target, 0o755).unwrap();
        std::os::unix::fs::symlink(&target, base.join(format!("tether-{}", uid()))).unwrap();
        let e = ensure_root_in(&base).unwrap_err();
        assert!(matches!(e, PrivateError::NotAFolder { .. }), "{e}");
        assert_eq!(
            std::fs::metadata(&target).unwrap().mode() & 0o777,
            0o755,
            "the link's target untouched"
        );
        std::fs::remove_dir_all(&base).unwrap();
        let m = std::fs::metadata(&root).unwrap();
        assert_eq!(m.uid(), uid());
        assert_eq!(m.mode() & 0o777, 0o700);
    }

    #[test]
    fn an_open_file_of_ours_is_sealed_and_the_others_are_left_alone() {
        let prefix = format!("tether_{}_sealtest{}_", uid(), std::process::id());
        let open = PathBuf::from(SHM).join(format!("{prefix}global_mgmt"));
        let other =
            PathBuf::from(SHM).join(format!("tether_{}_other{}", uid(), std::process::id()));
        for f in [&open, &other] {
            std::fs::write(f, b"x").unwrap();
            chmod(f, 0o666).unwrap();
        }
        check_shared(&prefix).unwrap();
        seal(&prefix).unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().mode() & 0o777;
        assert_eq!(mode(&open), 0o600);
        assert_eq!(mode(&other), 0o666, "another prefix is not touched");
        for f in [&open, &other] {
            std::fs::remove_file(f).unwrap();
        }
    }
}
