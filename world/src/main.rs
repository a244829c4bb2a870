//! `tether-world`: see `tether_world::cli`.
fn main() {
    std::process::exit(tether_world::cli::main());
}

/// mimalloc: a step allocates many small vectors (the solver's subproblems, the views).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
