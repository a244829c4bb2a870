//! `tether-agent`: see [`tether_agent::cli`].

fn main() -> std::process::ExitCode {
    tether_agent::cli::main()
}

/// mimalloc: a step allocates many small vectors (the solver's subproblems, the views).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
