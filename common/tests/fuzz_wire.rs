//! Fuzzing the agent's view decoding: any bytes in a view or input message decode to a value
//! or an error, never a panic. Seeded trials (ChaCha8), so a failure names its trial and
//! reruns the same: 2000 by default,
//! `TETHER_FUZZ_CASES=100000 cargo test --release -p tether-common --test fuzz_wire` for more.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tether_common::wire::{InputMsg, ViewMsg, Zeroed};

/// How many trials each test runs (`TETHER_FUZZ_CASES`, default 2000).
fn trials() -> u64 {
    std::env::var("TETHER_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000)
}

/// Up to `max - 1` random bytes.
fn random_bytes(rng: &mut ChaCha8Rng, max: usize) -> Vec<u8> {
    let n = rng.random_range(0..max);
    (0..n).map(|_| rng.random::<u8>()).collect()
}

fn from_bytes<T: Zeroed>(bytes: &[u8]) -> Box<T> {
    // SAFETY: `Zeroed` types are plain numbers: every bit pattern is a valid value.
    let mut m: Box<T> = unsafe { Box::new(std::mem::zeroed()) };
    let size = std::mem::size_of::<T>();
    // SAFETY: writes at most `size` bytes into the box we own.
    unsafe {
        std::ptr::copy_nonoverlapping(
            bytes.as_ptr(),
            (&mut *m as *mut T).cast::<u8>(),
            bytes.len().min(size),
        )
    };
    m
}

#[test]
fn any_view_bytes_decode_or_fail_cleanly() {
    for trial in 0..trials() {
        let mut rng = ChaCha8Rng::seed_from_u64(trial);
        let head = random_bytes(&mut rng, 512);
        let (n_agents, n_obstacles) = (rng.random::<u32>(), rng.random::<u32>());
        // Any 64 bits: NaN, infinities and subnormals included.
        let junk = f64::from_bits(rng.random::<u64>());
        let mut m = from_bytes::<ViewMsg>(&head);
        if n_agents % 3 == 0 {
            m.n_agents = n_agents % 80;
        }
        if n_obstacles % 3 == 0 {
            m.n_obstacles = n_obstacles % 600;
        }
        m.agents[0].offset[0] = junk;
        m.obstacles[0].radius = junk;
        let _ = m.kind();
        if let Ok(v) = m.to_view() {
            assert!(
                v.agents.len() <= tether_common::wire::MAX_SENSED,
                "trial {trial}"
            );
            assert!(
                v.agents
                    .iter()
                    .all(|a| a.offset.iter().all(|c| c.is_finite())),
                "trial {trial}: a non-finite offset got through"
            );
            assert!(
                v.obstacles
                    .iter()
                    .all(|c| c.radius.is_finite() && c.radius >= 0.0),
                "trial {trial}: a bad radius got through"
            );
        }
    }
}

#[test]
fn any_input_bytes_decode_or_fail_cleanly() {
    for trial in 0..trials() {
        let mut rng = ChaCha8Rng::seed_from_u64(trial);
        let m = from_bytes::<InputMsg>(&random_bytes(&mut rng, 256));
        let _ = m.kind();
        if let Ok(d) = m.to_decision() {
            assert!(
                d.weights.len() <= tether_common::wire::MAX_SENSED,
                "trial {trial}"
            );
        }
    }
}
