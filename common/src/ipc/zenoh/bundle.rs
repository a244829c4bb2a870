//! A keystore bundle: what one end of a run over Zenoh holds to prove who it is, in one
//! folder of the keystore `tether-world keys init` makes (`world/`, `agent-<id>/`).
//!
//! ```text
//! bundle.json   who it is: {"role": "agent", "id": 3, "cn": "tether-agent-3"}
//! ca.pem        the keystore's certificate authority, which signed every certificate
//! cert.pem      this end's certificate (common name `cn`)
//! key.pem       its private key (mode 0600)
//! zenoh.json5   a ready-to-use Zenoh configuration of this end, for other Zenoh tools
//! ```
//!
//! An agent's certificate is for the client side of mutual TLS (its common name,
//! `tether-agent-<id>`, is the subject of the world's access control); the world's for the
//! server side, naming the addresses agents connect to.

use crate::view::AgentId;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The file of a bundle that says who it is.
pub const BUNDLE_FILE: &str = "bundle.json";

/// The common name of agent `id`'s certificate: the subject the world's access control
/// gives agent `id`'s keys.
pub fn agent_name(id: AgentId) -> String {
    format!("tether-agent-{id}")
}

/// The common name of the world's certificate.
pub const WORLD_NAME: &str = "tether-world";

/// Which end a bundle is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "role")]
pub enum Role {
    /// The world, which listens.
    World,
    /// Agent `id`, which connects.
    Agent {
        /// Its id.
        id: AgentId,
    },
}

/// What `bundle.json` says.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BundleInfo {
    /// Which end.
    #[serde(flatten)]
    pub role: Role,
    /// Its certificate's common name.
    pub cn: String,
}

/// A bundle read from its folder: who it is and where its files are (absolute).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bundle {
    /// What `bundle.json` says.
    pub info: BundleInfo,
    /// The certificate authority.
    pub ca: PathBuf,
    /// This end's certificate.
    pub cert: PathBuf,
    /// Its private key.
    pub key: PathBuf,
}

/// Why a bundle cannot be used.
#[derive(Debug, Error)]
pub enum BundleError {
    /// A file of the bundle is missing or unreadable.
    #[error("{}: {source} (a bundle of `tether-world keys init`: bundle.json, ca.pem, cert.pem, key.pem)", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// `bundle.json` does not parse.
    #[error("{}: {source}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// The bundle is another end's.
    #[error("{}: the bundle of {theirs}, not of {ours}", dir.display())]
    Other {
        /// The bundle's folder.
        dir: PathBuf,
        /// Whose it is.
        theirs: String,
        /// Whose it should be.
        ours: String,
    },
}

impl Bundle {
    /// Reads the bundle in `dir`.
    pub fn load(dir: &Path) -> Result<Self, BundleError> {
        let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
        let path = dir.join(BUNDLE_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| BundleError::Read {
            path: path.clone(),
            source,
        })?;
        let info: BundleInfo =
            serde_json::from_str(&text).map_err(|source| BundleError::Parse { path, source })?;
        let file = |name: &str| {
            let p = dir.join(name);
            match std::fs::metadata(&p) {
                Ok(_) => Ok(p),
                Err(source) => Err(BundleError::Read { path: p, source }),
            }
        };
        Ok(Self {
            info,
            ca: file("ca.pem")?,
            cert: file("cert.pem")?,
            key: file("key.pem")?,
        })
    }

    /// The bundle of `role` in `dir`, or an error naming whose it is.
    pub fn load_for(dir: &Path, role: Role) -> Result<Self, BundleError> {
        let b = Self::load(dir)?;
        if b.info.role != role {
            let name = |r: Role| match r {
                Role::World => "the world".to_string(),
                Role::Agent { id } => format!("agent {id}"),
            };
            return Err(BundleError::Other {
                dir: dir.to_path_buf(),
                theirs: name(b.info.role),
                ours: name(role),
            });
        }
        Ok(b)
    }

    /// The agent id of an agent's bundle.
    pub fn agent_id(&self) -> Option<AgentId> {
        match self.info.role {
            Role::Agent { id } => Some(id),
            Role::World => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundle_json_says_who_it_is() {
        let info = BundleInfo {
            role: Role::Agent { id: 3 },
            cn: agent_name(3),
        };
        let text = serde_json::to_string(&info).unwrap();
        assert_eq!(text, r#"{"role":"agent","id":3,"cn":"tether-agent-3"}"#);
        assert_eq!(serde_json::from_str::<BundleInfo>(&text).unwrap(), info);
        let world: BundleInfo =
            serde_json::from_str(r#"{"role":"world","cn":"tether-world"}"#).unwrap();
        assert_eq!(world.role, Role::World);
    }
}
