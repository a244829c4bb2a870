//! `tether-leader`: see [`tether_leader::cli`].

fn main() -> std::process::ExitCode {
    tether_leader::cli::main()
}

/// mimalloc, as in the world and the agents (whose solves and views allocate many small
/// vectors per step).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
