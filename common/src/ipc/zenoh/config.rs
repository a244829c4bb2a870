//! The Zenoh configuration of both ends, built in code: peer mode, explicit endpoints (the
//! world listens, an agent listens on none and connects to the world), multicast scouting
//! off, and a lease of [`LEASE_MS`] so a frozen peer is given up within a few seconds.
//! `--zenoh-config FILE` gives the base instead of Zenoh's defaults (for TLS,
//! authentication, access control); the settings above are then set over it. With a
//! keystore bundle (`--keys`), the link is mutual TLS with the bundle's certificate, and
//! the world's access control is generated from the run ([`super::access`]).

use super::bundle::Bundle;
use std::path::PathBuf;
use std::time::Duration;
use thiserror::Error;
use zenoh::Config;

/// The lease of every Zenoh link of a run (ms): a peer that sends nothing for this long (a
/// frozen process, a cut cable) is closed, and its liveliness tokens go with it. 3 s: with
/// 1 s, the flood of refused messages in tests/security.rs cost a good link in about one run
/// in four on 2 cores, with 3 s in 1 of 21 (10 s did no better, 1 of 10). A dead process is
/// seen at once by its closed socket, a live but late agent by the step deadline.
pub const LEASE_MS: u64 = 3000;

/// Where one end of a run meets the other over Zenoh.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ZenohSettings {
    /// The world's endpoint (`tcp/IP:PORT`, `tls/HOST:PORT`): where it listens, where an
    /// agent connects.
    pub endpoint: String,
    /// A Zenoh configuration file as the base (`--zenoh-config`), or Zenoh's defaults.
    pub file: Option<PathBuf>,
    /// This end's keystore bundle (`--keys`): mutual TLS with its certificate.
    pub keys: Option<Bundle>,
}

impl ZenohSettings {
    /// At `endpoint`, on Zenoh's defaults, without keys.
    pub fn plain(endpoint: impl Into<String>) -> Self {
        Self {
            endpoint: endpoint.into(),
            file: None,
            keys: None,
        }
    }

    /// Whether the link these settings make is mutual TLS: a `tls/` endpoint with a
    /// keystore bundle, or with a `--zenoh-config` file that asks for it.
    pub fn mutual_tls(&self) -> bool {
        let tls = self.endpoint.starts_with("tls/");
        let asked = self.keys.is_some()
            || base(self)
                .ok()
                .and_then(|c| c.get_json("transport/link/tls/enable_mtls").ok())
                .is_some_and(|v| v == "true");
        tls && asked
    }
}

/// Why a Zenoh configuration could not be built.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The `--zenoh-config` file does not load.
    #[error("--zenoh-config {path}: {message}")]
    File {
        /// The file.
        path: String,
        /// Zenoh's error.
        message: String,
    },
    /// A setting Zenoh refused (an endpoint that does not parse, say).
    #[error("zenoh configuration {key} = {value}: {message}")]
    Key {
        /// The key.
        key: &'static str,
        /// The value.
        value: String,
        /// Zenoh's error.
        message: String,
    },
}

/// The world's configuration of run `run` whose agents `remote` come over Zenoh: listens on
/// `s.endpoint`, connects to none; with keys, the listening side of mutual TLS and the
/// run's access control.
pub fn world(
    s: &ZenohSettings,
    run: &str,
    remote: impl IntoIterator<Item = crate::view::AgentId>,
) -> Result<Config, ConfigError> {
    let mut c = base(s)?;
    set(&mut c, "listen/endpoints", endpoints(&s.endpoint))?;
    set(&mut c, "connect/endpoints", "[]".into())?;
    if let Some(b) = &s.keys {
        mutual_tls(
            &mut c,
            b,
            [
                "transport/link/tls/listen_certificate",
                "transport/link/tls/listen_private_key",
            ],
        )?;
        let acl = super::access::policy(run, remote).to_string();
        set(&mut c, "access_control", acl)?;
    }
    Ok(c)
}

/// An agent's configuration: connects to `s.endpoint` (failing after `timeout` if nothing
/// answers there), listens on none.
pub fn agent(s: &ZenohSettings, timeout: Duration) -> Result<Config, ConfigError> {
    let mut c = base(s)?;
    set(&mut c, "connect/endpoints", endpoints(&s.endpoint))?;
    set(&mut c, "listen/endpoints", "[]".into())?;
    set(
        &mut c,
        "connect/timeout_ms",
        timeout.as_millis().to_string(),
    )?;
    set(&mut c, "connect/exit_on_failure", "true".into())?;
    if let Some(b) = &s.keys {
        mutual_tls(
            &mut c,
            b,
            [
                "transport/link/tls/connect_certificate",
                "transport/link/tls/connect_private_key",
            ],
        )?;
    }
    Ok(c)
}

/// Mutual TLS with bundle `b`: its certificate and key under the keys of one side of the
/// link (`[certificate, private key]`: `listen_*` for the world, `connect_*` for an agent),
/// and the keystore's authority for the peer's.
fn mutual_tls(c: &mut Config, b: &Bundle, side: [&'static str; 2]) -> Result<(), ConfigError> {
    set(c, side[0], path(&b.cert))?;
    set(c, side[1], path(&b.key))?;
    set(c, "transport/link/tls/root_ca_certificate", path(&b.ca))?;
    set(c, "transport/link/tls/enable_mtls", "true".into())
}

/// A file's path as a JSON5 string.
fn path(p: &std::path::Path) -> String {
    serde_json::to_string(&p.display().to_string()).expect("a string encodes")
}

/// The file's configuration, or the default, with peer mode, no multicast and the lease.
fn base(s: &ZenohSettings) -> Result<Config, ConfigError> {
    let mut c = match &s.file {
        Some(path) => Config::from_file(path).map_err(|e| ConfigError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })?,
        None => Config::default(),
    };
    set(&mut c, "mode", r#""peer""#.into())?;
    set(&mut c, "scouting/multicast/enabled", "false".into())?;
    set(&mut c, "transport/link/tx/lease", LEASE_MS.to_string())?;
    Ok(c)
}

/// One endpoint as a JSON5 list.
fn endpoints(endpoint: &str) -> String {
    serde_json::to_string(&[endpoint]).expect("a string list encodes")
}

fn set(c: &mut Config, key: &'static str, value: String) -> Result<(), ConfigError> {
    c.insert_json5(key, &value).map_err(|e| ConfigError::Key {
        key,
        value,
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(endpoint: &str) -> ZenohSettings {
        ZenohSettings::plain(endpoint)
    }

    #[test]
    fn both_ends_use_explicit_endpoints_without_multicast() {
        let w = world(&settings("tcp/127.0.0.1:7447"), "r1", [1]).unwrap();
        let a = agent(&settings("tcp/127.0.0.1:7447"), Duration::from_secs(3)).unwrap();
        let get = |c: &Config, k: &str| c.get_json(k).unwrap();
        assert_eq!(get(&w, "listen/endpoints"), r#"["tcp/127.0.0.1:7447"]"#);
        assert_eq!(get(&a, "listen/endpoints"), "[]");
        assert_eq!(get(&a, "connect/endpoints"), r#"["tcp/127.0.0.1:7447"]"#);
        for c in [&w, &a] {
            assert_eq!(get(c, "scouting/multicast/enabled"), "false");
            assert_eq!(get(c, "transport/link/tx/lease"), "3000");
        }
    }

    #[test]
    fn a_bad_endpoint_or_file_is_named() {
        let e = world(&settings("nonsense"), "r1", [1])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("listen/endpoints") && e.contains("nonsense"),
            "{e}"
        );
        let e = world(
            &ZenohSettings {
                file: Some("no-such-zenoh.json5".into()),
                ..settings("tcp/127.0.0.1:1")
            },
            "r1",
            [1],
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("--zenoh-config no-such-zenoh.json5: "), "{e}");
    }
}
