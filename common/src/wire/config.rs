//! World to every agent, once: [`ConfigMsg`], the run's configuration as JSON.

use super::{count, WireError, Zeroed, CONFIG_BYTES};
use iceoryx2::prelude::ZeroCopySend;

/// World to every agent, once: the run's configuration as JSON (see `ipc::RunConfig`).
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("tether::ConfigMsg")]
pub struct ConfigMsg {
    /// Bytes used in `json`.
    pub len: u32,
    /// Padding, zero.
    pub pad: u32,
    /// The configuration as UTF-8 JSON; the first `len` bytes are used.
    pub json: [u8; CONFIG_BYTES],
}

// SAFETY: `#[repr(C)]` and made only of integers and arrays of them.
unsafe impl Zeroed for ConfigMsg {}

impl ConfigMsg {
    /// Writes `json` into this (zeroed) message.
    pub fn fill(&mut self, json: &str) -> Result<(), WireError> {
        let bytes = json.as_bytes();
        if bytes.len() > CONFIG_BYTES {
            return Err(WireError::TooMany {
                what: "run configuration bytes",
                count: bytes.len(),
                capacity: CONFIG_BYTES,
            });
        }
        self.json[..bytes.len()].copy_from_slice(bytes);
        self.len = bytes.len() as u32;
        Ok(())
    }

    /// The configuration's JSON text: the first `len` bytes, checked to be UTF-8.
    pub fn text(&self) -> Result<&str, WireError> {
        let len = count("config len", self.len, CONFIG_BYTES)?;
        std::str::from_utf8(&self.json[..len]).map_err(|e| WireError::Config(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::zeroed;

    #[test]
    fn the_configuration_fits_or_says_why() {
        let mut m = zeroed::<ConfigMsg>();
        m.fill("{\"a\":1}").unwrap();
        assert_eq!(m.text().unwrap(), "{\"a\":1}");
        assert!(zeroed::<ConfigMsg>()
            .fill(&"x".repeat(CONFIG_BYTES + 1))
            .is_err());
        m.len = u32::MAX;
        assert!(m.text().is_err());
    }
}
