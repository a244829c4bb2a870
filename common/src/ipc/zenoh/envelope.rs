//! The header of every Zenoh message of tether: a magic, the protocol version and the kind,
//! then the body. The bodies of views and inputs are the iceoryx2 wire messages
//! ([`crate::wire`]) byte for byte, so they get the same decode and the same checks.
//!
//! A message of another protocol version is refused with both versions named
//! ([`EnvelopeError::Version`]). For tests only, the environment variable
//! [`VERSION_OVERRIDE`] sets the version a process speaks (to play an agent of another
//! release).

use crate::wire::Zeroed;
use thiserror::Error;

/// The version of tether's Zenoh protocol this build speaks: 2 since views carry the agent's
/// own velocity and heading (issue 32).
pub const PROTOCOL: u32 = 2;

/// For tests only: the protocol version this process speaks instead of [`PROTOCOL`].
pub const VERSION_OVERRIDE: &str = "TETHER_ZENOH_TEST_PROTOCOL";

const MAGIC: [u8; 4] = *b"TTHR";
const HEADER: usize = 12;

/// What a message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Kind {
    /// An agent's join request (the configuration query's payload): [`super::Join`] JSON.
    Join = 1,
    /// The run configuration (the reply to a join): [`super::super::RunConfig`] JSON.
    Config = 2,
    /// A view or a stop: a [`crate::wire::ViewMsg`].
    View = 3,
    /// A hello or a decision: a [`crate::wire::InputMsg`].
    Input = 4,
}

/// A message that is not a tether message of this version.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EnvelopeError {
    /// Too short, or without the magic.
    #[error("not a tether message ({0} bytes)")]
    NotTether(usize),
    /// Another protocol version.
    #[error("protocol version mismatch: the peer speaks tether Zenoh protocol {theirs}, this process {ours}")]
    Version {
        /// The sender's.
        theirs: u32,
        /// This process's.
        ours: u32,
    },
    /// Another kind than expected.
    #[error("a message of kind {got} where kind {want:?} was expected")]
    Kind {
        /// The code received.
        got: u32,
        /// The kind expected.
        want: Kind,
    },
    /// A body of the wrong size for its message.
    #[error("a {want:?} body of {got} bytes, not {size}")]
    Size {
        /// The kind.
        want: Kind,
        /// Its length.
        got: usize,
        /// The message's size.
        size: usize,
    },
}

/// The protocol version this process speaks: [`PROTOCOL`], unless a test sets
/// [`VERSION_OVERRIDE`].
pub fn version() -> u32 {
    std::env::var(VERSION_OVERRIDE)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(PROTOCOL)
}

/// `body` behind the header of a `kind` message.
pub fn seal(kind: Kind, body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + body.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&version().to_le_bytes());
    out.extend_from_slice(&(kind as u32).to_le_bytes());
    out.extend_from_slice(body);
    out
}

/// The body of `bytes` if it is a `want` message of this process's version.
pub fn open(bytes: &[u8], want: Kind) -> Result<&[u8], EnvelopeError> {
    if bytes.len() < HEADER || bytes[..4] != MAGIC {
        return Err(EnvelopeError::NotTether(bytes.len()));
    }
    let word = |k: usize| u32::from_le_bytes(bytes[k..k + 4].try_into().expect("4 bytes"));
    let (theirs, ours) = (word(4), version());
    if theirs != ours {
        return Err(EnvelopeError::Version { theirs, ours });
    }
    if word(8) != want as u32 {
        return Err(EnvelopeError::Kind { got: word(8), want });
    }
    Ok(&bytes[HEADER..])
}

/// A wire message as the bytes of its body.
pub fn body<T: Zeroed>(m: &T) -> &[u8] {
    // SAFETY: `Zeroed` types are `#[repr(C)]` integers and floats with explicit padding
    // fields, so every byte is initialised.
    unsafe { std::slice::from_raw_parts((m as *const T).cast::<u8>(), size_of::<T>()) }
}

/// A zeroed wire message on the heap, to fill in.
pub fn zeroed<T: Zeroed>() -> Box<T> {
    // SAFETY: the all-zero bit pattern is a valid `T` (what `Zeroed` promises).
    unsafe { Box::<T>::new_zeroed().assume_init() }
}

/// The wire message a `want` message carries (checked for size only: its fields are checked
/// by its own decode, as over iceoryx2).
pub fn message<T: Zeroed>(bytes: &[u8], want: Kind) -> Result<Box<T>, EnvelopeError> {
    let b = open(bytes, want)?;
    if b.len() != size_of::<T>() {
        return Err(EnvelopeError::Size {
            want,
            got: b.len(),
            size: size_of::<T>(),
        });
    }
    let mut m = zeroed::<T>();
    // SAFETY: `b` has exactly the size of `T`, and any bit pattern of a `Zeroed` type is
    // valid (integers and floats only).
    unsafe { std::ptr::copy_nonoverlapping(b.as_ptr(), (&mut *m as *mut T).cast::<u8>(), b.len()) };
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::InputMsg;

    #[test]
    fn a_message_comes_back_whole_and_its_kind_is_checked() {
        let mut m = zeroed::<InputMsg>();
        m.step = 7;
        m.agent = 3;
        m.input = [0.5, -1.25];
        let bytes = seal(Kind::Input, body(&*m));
        let back: Box<InputMsg> = message(&bytes, Kind::Input).unwrap();
        assert_eq!((back.step, back.agent, back.input), (7, 3, [0.5, -1.25]));
        assert_eq!(
            message::<InputMsg>(&bytes, Kind::View).unwrap_err(),
            EnvelopeError::Kind {
                got: 4,
                want: Kind::View
            }
        );
        assert!(matches!(
            message::<InputMsg>(&bytes[..40], Kind::Input),
            Err(EnvelopeError::Size { .. })
        ));
        assert_eq!(open(b"nope", Kind::Input), Err(EnvelopeError::NotTether(4)));
    }

    #[test]
    fn another_version_is_refused_naming_both() {
        let mut bytes = seal(Kind::Config, b"{}");
        bytes[4..8].copy_from_slice(&9u32.to_le_bytes());
        let e = open(&bytes, Kind::Config).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("protocol version mismatch: the peer speaks tether Zenoh protocol 9, this process {PROTOCOL}")
        );
    }
}
