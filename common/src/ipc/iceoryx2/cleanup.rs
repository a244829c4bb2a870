//! Dead-run cleanup: the iceoryx2 files a run leaves on the machine (`/dev/shm/<prefix>*`
//! and files under the user's root path), removed when no process of the run is alive: at
//! the end of a run, by an agent that found no world, and at the next world's start for
//! runs whose world was killed.

use super::channel::Ipc;
use super::names::{config, prefix};
use super::private::{root, uid, SHM};
use iceoryx2::prelude::*;
use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::time::Duration;

/// Whether any node of the run of `cfg` may still be alive. A node that cannot be told
/// apart, or a node list that fails (nodes come and go while it is read), counts as alive:
/// a run's files are removed only when it is certainly dead.
fn has_live_node(cfg: &Config) -> bool {
    let mut alive = false;
    let listed = Node::<Ipc>::list(cfg, |state| {
        alive |= !matches!(state, NodeState::Dead(_));
        CallbackProgression::Continue
    });
    alive || listed.is_err()
}

/// Removes the files of run `run` when no live node uses it any more (an agent that found
/// no world leaves nothing behind).
pub(crate) fn tidy_if_unused(run: &str, cfg: &Config) {
    if !has_live_node(cfg) {
        let _ = remove_run_files(run);
    }
}

/// Removes the iceoryx2 files of every tether run of this user that has no live process
/// any more (a world killed with SIGKILL, say): returns the runs cleaned. Runs with a live
/// node, and other users' runs, are left alone.
pub fn clean_dead_runs() -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(SHM) else {
        return Vec::new();
    };
    let mine = format!("tether_{}_", uid());
    // run -> how long ago its newest file was made: a run whose files are younger than a
    // second may be starting (files made, node not yet listed), so it is left alone
    let mut newest: std::collections::BTreeMap<String, Duration> =
        std::collections::BTreeMap::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(run) = name
            .strip_prefix(mine.as_str())
            .and_then(|r| r.split('_').next())
        else {
            continue;
        };
        let age = e
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .unwrap_or_default();
        let slot = newest.entry(run.to_string()).or_insert(age);
        *slot = (*slot).min(age);
    }
    let mut runs: Vec<String> = newest
        .into_iter()
        .filter(|(_, age)| *age > Duration::from_secs(1))
        .map(|(run, _)| run)
        .collect();
    runs.retain(|run| {
        let Ok(cfg) = config(run) else { return false };
        !has_live_node(&cfg) && remove_run_files(run).is_ok()
    });
    runs
}

/// Removes every file iceoryx2 left for run `run` (`/dev/shm/<prefix>*` and files under its
/// root path starting with the prefix): returns how many. Call only when no process of the
/// run is alive.
pub fn remove_run_files(run: &str) -> std::io::Result<usize> {
    let prefix = prefix(run);
    let mut removed = 0;
    sweep(Path::new(SHM), &prefix, &mut removed, false)?;
    sweep(&root(), &prefix, &mut removed, true)?;
    Ok(removed)
}

/// Removes the files of `dir` whose names start with `prefix` (and, with `recurse`, of its
/// folders), counting them in `removed`. A folder that cannot be read is skipped, and a file
/// of another user is left alone (root could remove it; a planted file is refused by
/// [`super::private::check_shared`] instead, naming it).
fn sweep(dir: &Path, prefix: &str, removed: &mut usize, recurse: bool) -> std::io::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let path = e.path();
        let name = e.file_name();
        if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            if recurse {
                let before = *removed;
                sweep(&path, prefix, removed, true)?;
                // a node's folder (`nodes/<id>/`) that held only the run's files goes too;
                // one that still holds anything stays (remove_dir refuses it)
                if *removed > before {
                    let _ = std::fs::remove_dir(&path);
                }
            }
        } else if name.to_string_lossy().starts_with(prefix)
            && e.metadata().is_ok_and(|m| m.uid() == uid())
            && std::fs::remove_file(&path).is_ok()
        {
            *removed += 1;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_runs_files_are_removed_and_no_other_runs() {
        let run = format!("cleanup{}", std::process::id());
        let dir = std::env::temp_dir().join(format!("tether-sweep-{run}"));
        std::fs::create_dir_all(dir.join("nested")).unwrap();
        let mine = prefix(&run);
        for f in [
            dir.join(format!("{mine}a")),
            dir.join("nested").join(format!("{mine}b")),
            dir.join(format!("tether_other{}_c", std::process::id())),
        ] {
            std::fs::write(f, b"x").unwrap();
        }
        std::fs::create_dir_all(dir.join("shared")).unwrap();
        let theirs = dir
            .join("shared")
            .join(format!("tether_other{}_d", std::process::id()));
        std::fs::write(&theirs, b"x").unwrap();
        std::fs::write(dir.join("shared").join(format!("{mine}e")), b"x").unwrap();
        let mut removed = 0;
        sweep(&dir, &mine, &mut removed, false).unwrap();
        assert_eq!(removed, 1, "only the top folder without recursion");
        sweep(&dir, &mine, &mut removed, true).unwrap();
        assert_eq!(removed, 3);
        assert!(
            !dir.join("nested").exists(),
            "a folder emptied of the run's files goes"
        );
        assert!(
            theirs.exists(),
            "a folder holding another run's file stays, with it"
        );
        assert!(dir
            .join(format!("tether_other{}_c", std::process::id()))
            .exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
