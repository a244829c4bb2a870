//! The machine's capacity an iceoryx2 run needs: open files in the world and free shared
//! memory, both growing with N.

/// Most agents a run may have in processes mode: each service's limits are sized for the
/// run's N, and [`check_capacity`] scales the open files and shared memory it needs. It has
/// nothing to do with the per-view cap [`crate::wire::MAX_SENSED`]: in-process flocks go to
/// the scenario's cap of 10,000.
pub const MAX_PROCESS_AGENTS: usize = 256;

/// Raises the soft limit of open files to the hard limit; returns the limit in force.
pub(crate) fn raise_fd_limit() -> u64 {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit/setrlimit read and write the struct we own.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) != 0 {
            return u64::MAX;
        }
        if lim.rlim_cur < lim.rlim_max {
            let raised = libc::rlimit {
                rlim_cur: lim.rlim_max,
                rlim_max: lim.rlim_max,
            };
            if libc::setrlimit(libc::RLIMIT_NOFILE, &raised) == 0 {
                return raised.rlim_cur;
            }
        }
        lim.rlim_cur
    }
}

/// Free bytes of the shared-memory file system.
pub(crate) fn shm_free() -> Option<u64> {
    let path = std::ffi::CString::new("/dev/shm").expect("no NUL");
    // SAFETY: statvfs writes into the struct we own; the path is NUL-terminated.
    unsafe {
        let mut st: libc::statvfs = std::mem::zeroed();
        (libc::statvfs(path.as_ptr(), &mut st) == 0)
            .then(|| st.f_bavail as u64 * st.f_frsize as u64)
    }
}

/// Checks that the machine's limits fit a flock of `n`: the world holds about 10 file
/// descriptors per agent (measured: 68 for 5 agents, 658 for 64) and the run maps about
/// 20 KB of shared memory per agent (1.4 MB for 64); the margins here are generous.
pub fn check_capacity(
    n: usize,
    open_files: u64,
    shm_free: Option<u64>,
) -> Result<(), CapacityError> {
    let files = 32 + 12 * n as u64;
    if open_files < files {
        return Err(CapacityError::OpenFiles {
            n,
            files,
            limit: open_files,
        });
    }
    let shm = (4 << 20) + (100 << 10) * n as u64;
    if let Some(free) = shm_free.filter(|&f| f < shm) {
        return Err(CapacityError::SharedMemory {
            n,
            mb: shm >> 20,
            free_mb: free >> 20,
        });
    }
    Ok(())
}

/// What the machine lacks for a flock of processes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CapacityError {
    /// Too few open files for the world.
    #[error("{n} agents need about {files} open files in the world, the limit is {limit}: raise it (ulimit -n {files})")]
    OpenFiles {
        /// The agents.
        n: usize,
        /// The files they need.
        files: u64,
        /// The limit in force.
        limit: u64,
    },
    /// Too little free shared memory.
    #[error("{n} agents need about {mb} MB of shared memory, /dev/shm has {free_mb} MB free: enlarge it (in docker: --shm-size)")]
    SharedMemory {
        /// The agents.
        n: usize,
        /// What they need (MB).
        mb: u64,
        /// What is free (MB).
        free_mb: u64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_name_what_to_raise() {
        assert!(check_capacity(5, 1024, Some(64 << 20)).is_ok());
        // the processes cap fits a common 4096 open files and 64 MB of /dev/shm
        assert!(check_capacity(MAX_PROCESS_AGENTS, 4096, Some(64 << 20)).is_ok());
        assert!(check_capacity(MAX_PROCESS_AGENTS, 1024, Some(64 << 20)).is_err());
        let e = check_capacity(64, 256, Some(64 << 20))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("ulimit -n 800") && e.contains("limit is 256"),
            "{e}"
        );
        let e = check_capacity(64, 4096, Some(2 << 20))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("/dev/shm has 2 MB free") && e.contains("--shm-size"),
            "{e}"
        );
    }
}
