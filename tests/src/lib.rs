//! # tether-tests: the test kit
//!
//! What the tests of every tether crate share, so that each piece of setup lives in one place:
//!
//! - [`WorldCmd`]: the `tether-world` command line with a clean environment, built flag by
//!   flag; [`agent_cmd`] and [`leader_cmd`] for agents started by hand;
//! - [`TempRun`]: a unique run name and folder that checks, when dropped, that the run left
//!   no process and no iceoryx2 file behind;
//! - [`trajectory`] and the other readers of a run folder ([`records`]);
//! - [`Rng`]: one seeded random generator for random trials;
//! - [`netns`]: two network namespaces of the test's own joined by a delayed veth pair, for
//!   agents on "another computer";
//! - the output checks of the command-line tests ([`describe`], [`assert_one_line_failure`]).
//!
//! Of the tether libraries the kit takes only `tether-common` (for `TrajectoryRow`); it
//! drives the binaries and reads the files they write, so `tether-world` and
//! `tether-agent` can take it as a dev-dependency.

pub mod cmd;
pub mod netns;
pub mod records;
pub mod rng;
pub mod run;

pub use cmd::{
    agent_cmd, assert_all_exit, assert_no_panic, assert_one_line_failure, bin, counts, describe,
    leader_cmd, lines, stderr, stdout, wait_for_exit, WorldCmd,
};
pub use records::{
    assert_checks, file_sha256, json, outcome, summary, trajectory, trajectory_bytes,
    trajectory_sha256, wait_for_lines, write_trajectory, RowStatus, TrajectoryRow,
};
pub use rng::Rng;
pub use run::{
    engine_of, iceoryx_files, parent_of, processes_with, rss_kb, run_name, shm_prefix, uid, TempRun,
};

use std::path::{Path, PathBuf};

/// The presets shipped in `world/scenarios/`.
pub const PRESETS: [&str; 6] = [
    "default",
    "fig3-12",
    "fig3-13",
    "fig3-14",
    "ch2-open",
    "open-wide",
];

/// The outcome names of `summary.json` (DESIGN decisions 6-7).
pub const OUTCOMES: [&str; 6] = [
    "reached",
    "collision",
    "disconnected",
    "deadlock",
    "timeout",
    "interrupted",
];

/// The workspace root (the folder above `tests/`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ lies inside the workspace")
        .to_path_buf()
}

/// A scenario fixture of the world's tests, `world/tests/fixtures/NAME`.
pub fn fixture(name: &str) -> PathBuf {
    workspace_root()
        .join("world")
        .join("tests")
        .join("fixtures")
        .join(name)
}

/// A path as a command-line argument (the temp dir and the workspace have UTF-8 paths).
pub fn s(p: &Path) -> &str {
    p.to_str()
        .unwrap_or_else(|| panic!("{}: not a UTF-8 path", p.display()))
}
