//! The upper halves of the CPU's vector registers, which SIMD code can leave in use.
//!
//! On x86-64, code built for the baseline target (SSE2: Clarabel, the MPC, the world) runs
//! slower while the upper halves of the AVX registers are in use, and a new thread starts with
//! the state of the thread that spawns it. faer's kernels (the Fiedler value past the dense
//! cap) return with them in use: on AMD Zen 5, every solve of the in-process engine's threads
//! spawned after that, and of the world's own thread, then took 1.7x as long (`bench
//! --scaling 1000,1000 --steps 25 --set formation.kind=staggered`: 107 µs of work per
//! agent-step in the first row, 197 in the second). [`clear_upper`] after such code ends it.

/// Marks the upper halves of the vector registers unused (`vzeroupper`) where the CPU has
/// AVX; nothing elsewhere. No value any code reads changes.
pub fn clear_upper() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked above).
        unsafe { zero_upper() }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}

/// Whether the upper halves of the AVX registers are in use on this thread (XINUSE bits 2
/// and 6: `YMM_Hi128`, `ZMM_Hi256`), where the CPU tells (`xgetbv` with `ecx` = 1); `None`
/// where it does not.
pub fn upper_in_use() -> Option<bool> {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::__cpuid_count;
        #[allow(unused_unsafe)]
        // SAFETY: CPUID exists on every x86-64 CPU.
        let leaf = unsafe { __cpuid_count(0xD, 1) };
        let xgetbv1 = leaf.eax & (1 << 2) != 0;
        if xgetbv1 && std::arch::is_x86_feature_detected!("xsave") {
            // SAFETY: the CPU has XSAVE and XGETBV with ecx = 1 (checked above).
            let in_use = unsafe { xinuse() };
            return Some(in_use & ((1 << 2) | (1 << 6)) != 0);
        }
    }
    None
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "xsave")]
fn xinuse() -> u64 {
    // SAFETY: the caller checked XGETBV's support of ecx = 1.
    unsafe { std::arch::x86_64::_xgetbv(1) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clearing_leaves_the_upper_halves_unused() {
        clear_upper();
        match upper_in_use() {
            Some(in_use) => assert!(!in_use, "in use right after vzeroupper"),
            None => eprintln!("skipped: this CPU does not report XINUSE (xgetbv with ecx = 1)"),
        }
    }
}
