//! The header of every Zenoh message of tether: a magic, the protocol version and the kind,
//! then the body. The bodies of views and inputs are the iceoryx2 wire messages
//! ([`crate::wire`]) byte for byte, so they get the same decode and the same checks, behind
//! a frame of their own: a view carries its agent's [`Ticket`] (what the world gave it when
//! it joined), an input the same ticket, the sender's session id and how many views the
//! agent refused since its last input ([`InputFrame`]). A message without the right ticket
//! is no one's to obey: the world records an input with another as `forged`, an agent
//! refuses such a view and says so.
//!
//! A message of another protocol version is refused with both versions named
//! ([`EnvelopeError::Version`]). For tests only, the environment variable
//! [`VERSION_OVERRIDE`] sets the version a process speaks (to play an agent of another
//! release).

use crate::wire::Zeroed;
use thiserror::Error;

/// The version of tether's Zenoh protocol this build speaks: 2 since joins have a key per
/// id and views and inputs a ticket, 3 since views carry the agent's own velocity and
/// heading (issue 32), 4 since an input may be a controller's failure with its reason
/// (issue 29).
pub const PROTOCOL: u32 = 4;

/// What the world gives an agent that joined: 16 bytes no one else knows, carried by every
/// view and input of that agent.
pub type Ticket = [u8; 16];

/// The bytes of a session id in an input's frame (its hex, padded with zeros).
pub const SESSION_BYTES: usize = 32;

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
    /// A hello or a decision: an [`InputFrame`], then a [`crate::wire::InputMsg`].
    Input = 4,
    /// The answer to a join: [`super::Admission`] JSON (the configuration and the ticket).
    Admission = 5,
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
    wire(b, want)
}

/// `b`, exactly one wire message `T` of a `want` message.
fn wire<T: Zeroed>(b: &[u8], want: Kind) -> Result<Box<T>, EnvelopeError> {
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

/// A view `m` for the agent holding `ticket`.
pub fn seal_view(ticket: &Ticket, m: &crate::wire::ViewMsg) -> Vec<u8> {
    seal(Kind::View, &[&ticket[..], body(m)].concat())
}

/// The ticket and the view of a view message.
pub fn open_view(bytes: &[u8]) -> Result<(Ticket, Box<crate::wire::ViewMsg>), EnvelopeError> {
    let b = open(bytes, Kind::View)?;
    let (ticket, rest) = split::<16>(b, Kind::View)?;
    Ok((ticket, wire(rest, Kind::View)?))
}

/// What frames an input: the sender's ticket, its session and the views it refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputFrame {
    /// The ticket the world gave this agent.
    pub ticket: Ticket,
    /// The sender's Zenoh session id (hex), as it says.
    pub session: [u8; SESSION_BYTES],
    /// Views it refused (a wrong ticket, or undecodable) since its last input.
    pub refused: u32,
}

impl InputFrame {
    /// The session id as text.
    pub fn session(&self) -> String {
        let end = self
            .session
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(SESSION_BYTES);
        String::from_utf8_lossy(&self.session[..end]).into_owned()
    }

    /// A frame of session `zid` (its first [`SESSION_BYTES`] bytes).
    pub fn new(ticket: Ticket, zid: &str, refused: u32) -> Self {
        let mut session = [0u8; SESSION_BYTES];
        let n = zid.len().min(SESSION_BYTES);
        session[..n].copy_from_slice(&zid.as_bytes()[..n]);
        Self {
            ticket,
            session,
            refused,
        }
    }
}

/// An input `m` in `frame`.
pub fn seal_input(frame: &InputFrame, m: &crate::wire::InputMsg) -> Vec<u8> {
    let parts: [&[u8]; 4] = [
        &frame.ticket,
        &frame.session,
        &frame.refused.to_le_bytes(),
        body(m),
    ];
    seal(Kind::Input, &parts.concat())
}

/// The frame and the input of an input message.
pub fn open_input(bytes: &[u8]) -> Result<(InputFrame, Box<crate::wire::InputMsg>), EnvelopeError> {
    let b = open(bytes, Kind::Input)?;
    let (ticket, rest) = split::<16>(b, Kind::Input)?;
    let (session, rest) = split::<SESSION_BYTES>(rest, Kind::Input)?;
    let (refused, rest) = split::<4>(rest, Kind::Input)?;
    let frame = InputFrame {
        ticket,
        session,
        refused: u32::from_le_bytes(refused),
    };
    Ok((frame, wire(rest, Kind::Input)?))
}

/// The first `N` bytes of `b` and the rest, or a size error of a `want` message.
fn split<const N: usize>(b: &[u8], want: Kind) -> Result<([u8; N], &[u8]), EnvelopeError> {
    if b.len() < N {
        return Err(EnvelopeError::Size {
            want,
            got: b.len(),
            size: N,
        });
    }
    let (head, rest) = b.split_at(N);
    Ok((head.try_into().expect("N bytes"), rest))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::InputMsg;

    #[test]
    fn views_and_inputs_carry_their_ticket_and_frame() {
        let ticket: Ticket = [7; 16];
        let mut v = zeroed::<crate::wire::ViewMsg>();
        v.step = 3;
        let (t, back) = open_view(&seal_view(&ticket, &v)).unwrap();
        assert_eq!((t, back.step), (ticket, 3));
        let mut m = zeroed::<InputMsg>();
        m.step = 9;
        let frame = InputFrame::new(ticket, "a1b2", 2);
        let (f, back) = open_input(&seal_input(&frame, &m)).unwrap();
        assert_eq!((f, back.step, f.session()), (frame, 9, "a1b2".to_string()));
        // a seven-byte "view" is an error, never a panic
        assert!(open_view(&seal(Kind::View, b"garbage")).is_err());
        assert!(open_view(b"7 bytes").is_err());
    }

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
