//! Bytes no one can guess, from the system's random source (`/dev/urandom`): the fresh run
//! names and the tickets of agents that join over Zenoh.

use std::io::Read;

/// `N` bytes from `/dev/urandom`; should it be unreadable, the clock's nanoseconds mixed
/// with the process id (not secret, but never the same twice in a process).
pub fn bytes<const N: usize>() -> [u8; N] {
    let mut out = [0u8; N];
    let read = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut out));
    if read.is_err() {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let seed =
            ns ^ (u64::from(std::process::id()) << 32) ^ COUNTER.fetch_add(1, Ordering::Relaxed);
        for (k, b) in out.iter_mut().enumerate() {
            *b = (seed.rotate_left(8 * (k as u32 % 8)) >> 56) as u8 ^ k as u8;
        }
    }
    out
}

/// `bytes` as lower-case hex.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_draws_differ_and_hex_is_two_digits_a_byte() {
        assert_ne!(bytes::<16>(), bytes::<16>());
        assert_eq!(hex(&[0, 15, 255]), "000fff");
    }
}
