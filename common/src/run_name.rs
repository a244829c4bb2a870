//! The name of a run: what every process of one run is told (`--run NAME`), and what
//! names its files (the iceoryx2 prefix) and its Zenoh keys (`tether/<run>/...`).

use thiserror::Error;

/// A run name iceoryx2 cannot use as a prefix.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("run name {0:?}: use 1-32 characters out of A-Z a-z 0-9 -, not starting with -")]
pub struct RunNameError(pub String);

/// The one rule of run names: 1-32 characters out of A-Z a-z 0-9 `-`, not starting with
/// `-`. No `_`: it ends the run's name inside the prefix, so a dead run's files can be told
/// apart. No leading `-`: the world passes the name to its agents as `--run NAME`, where it
/// would be read as a flag.
pub fn check_run_name(run: &str) -> Result<(), RunNameError> {
    let ok = !run.is_empty()
        && run.len() <= 32
        && !run.starts_with('-')
        && run.chars().all(|c| c.is_ascii_alphanumeric() || c == '-');
    if ok {
        Ok(())
    } else {
        Err(RunNameError(run.to_string()))
    }
}

/// A fresh run name no one can guess: `w<pid>-<16 hex digits>` from the system's random
/// source, so that files planted ahead under the names a run would take cannot block it.
/// The same for the whole process (a run's every part takes the one name).
pub fn fresh() -> &'static str {
    static NAME: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    NAME.get_or_init(|| {
        let draw = crate::random::bytes::<8>();
        format!("w{}-{}", std::process::id(), crate::random::hex(&draw))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fresh_name_is_a_run_name_and_stays_the_same_in_one_process() {
        let name = fresh();
        check_run_name(name).unwrap();
        assert_eq!(name, fresh());
        let (pid, hex) = name[1..].split_once('-').unwrap();
        assert_eq!(pid, std::process::id().to_string());
        assert_eq!(hex.len(), 16);
        assert!(u64::from_str_radix(hex, 16).is_ok());
    }
}
