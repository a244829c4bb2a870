//! `--pin`: each process of a processes run on one CPU of those this process may use (off by
//! default). The world takes the first; agent `i` the `i mod C`-th of the `C` allowed, so on
//! 2 CPUs the odd ids share one and the even ids the world's. A wake-up on the same CPU
//! costs a few µs where one across CPUs can cost tens on a VM (the iceoryx2 notes), at the
//! price of the scheduler no longer moving a process to an idle CPU.

/// The CPUs this process may run on, in order (empty if the kernel would not say).
pub(super) fn allowed() -> Vec<usize> {
    // SAFETY: `set` is ours and sized as the call is told.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

/// The CPU of agent `id` among `cpus` (not empty).
pub(super) fn cpu_of(id: u32, cpus: &[usize]) -> usize {
    cpus[id as usize % cpus.len()]
}

/// Pins the calling process (its calling thread, the one a processes run has) to `cpu`.
/// Async-signal-safe: a child calls it between fork and exec. Returns whether it took.
pub(super) fn pin(cpu: usize) -> bool {
    pin_to(&[cpu])
}

/// Lets the calling thread run on `cpus` again (what [`allowed`] said before a [`pin`]).
pub(super) fn pin_to(cpus: &[usize]) -> bool {
    // SAFETY: `set` is ours and sized as the call is told; only syscalls, no allocation.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus {
            libc::CPU_SET(c, &mut set);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pinned_thread_runs_on_its_cpu_alone_and_is_let_go_again() {
        // on a thread of its own: the test harness's other threads keep their CPUs
        std::thread::spawn(|| {
            let cpus = allowed();
            assert!(!cpus.is_empty(), "sched_getaffinity said nothing");
            let last = *cpus.last().unwrap();
            assert!(pin(last));
            assert_eq!(allowed(), [last]);
            assert!(pin_to(&cpus));
            assert_eq!(allowed(), cpus);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn agents_go_round_the_cpus_by_id() {
        let cpus = [0, 1];
        let of: Vec<usize> = (1..=5).map(|id| cpu_of(id, &cpus)).collect();
        assert_eq!(of, [1, 0, 1, 0, 1]);
        assert_eq!(cpu_of(7, &[3]), 3);
    }
}
