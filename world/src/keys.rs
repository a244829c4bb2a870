//! `tether-world keys`: the keystore of a run over Zenoh with mutual TLS, made with rcgen (no
//! openssl). A certificate authority, one certificate per agent id (the client side, common
//! name `tether-agent-<id>`) and the world's (the server side, naming the addresses agents
//! connect to), each in a bundle folder that one end takes with `--keys`
//! ([`tether_common::ipc::zenoh::bundle`]):
//!
//! ```text
//! KEYS/ca.pem          the authority's certificate (every bundle holds a copy)
//! KEYS/ca-key.pem      its private key: keep it where `keys add` runs, give it to no one
//! KEYS/world/          the world's bundle (run --keys KEYS takes it)
//! KEYS/agent-<id>/     agent <id>'s bundle: copy this folder, and only this, to its host
//! ```
//!
//! Every folder is made 0700 and every private key 0600; nothing that exists is
//! overwritten. Each bundle's `zenoh.json5` is a Zenoh configuration of that end with its
//! certificates inline, for other Zenoh tools; the world's holds an access control for any
//! run of the keystore's agents.

use rcgen::{
    BasicConstraints, CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa,
    Issuer, KeyPair, KeyUsagePurpose,
};
use std::io::Write;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use tether_common::ipc::zenoh::access;
use tether_common::ipc::zenoh::bundle::{agent_name, BundleInfo, Role, BUNDLE_FILE, WORLD_NAME};
use tether_common::AgentId;
use thiserror::Error;

/// The common name of the keystore's authority.
const CA_NAME: &str = "tether CA";

/// The most agents a keystore is made for at once.
pub const MAX_KEYS: u32 = 10_000;

/// Why a keystore could not be made or grown.
#[derive(Debug, Error)]
pub enum KeysError {
    /// The keystore exists already (`init`), or a bundle does (`add`).
    #[error("{}: exists already: tether never overwrites it (add ids with `tether-world keys add`)", path.display())]
    Exists {
        /// The path.
        path: PathBuf,
    },
    /// A file cannot be written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A certificate could not be made (an address that is not one, say).
    #[error("certificate of {who}: {source}")]
    Certificate {
        /// Whose.
        who: String,
        /// Why.
        source: rcgen::Error,
    },
    /// An id out of range.
    #[error("agent id {0}: give ids from 1 to {MAX_KEYS}")]
    Id(u32),
}

/// What `keys init` or `keys add` made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Made {
    /// The bundles made, in order.
    pub bundles: Vec<PathBuf>,
}

/// `keys init DIR --agents N --host H...`: a new keystore in `dir` (which must not exist)
/// with the world's bundle (its certificate naming `hosts`) and agents 1..=`agents`'.
pub fn init(dir: &Path, agents: u32, hosts: &[String]) -> Result<Made, KeysError> {
    if !(1..=MAX_KEYS).contains(&agents) {
        return Err(KeysError::Id(agents));
    }
    if std::fs::symlink_metadata(dir).is_ok() {
        return Err(KeysError::Exists {
            path: dir.to_path_buf(),
        });
    }
    make_dir(dir)?;
    let ca_key = KeyPair::generate().map_err(cert("the authority"))?;
    let ca = ca_params()
        .self_signed(&ca_key)
        .map_err(cert("the authority"))?;
    write(&dir.join("ca.pem"), ca.pem().as_bytes(), 0o644)?;
    write(
        &dir.join("ca-key.pem"),
        ca_key.serialize_pem().as_bytes(),
        0o600,
    )?;
    let issuer = Issuer::new(ca_params(), ca_key);
    let mut bundles = vec![world_bundle(dir, &issuer, &ca.pem(), hosts, agents)?];
    for id in 1..=agents {
        bundles.push(agent_bundle(dir, &issuer, &ca.pem(), id)?);
    }
    Ok(Made { bundles })
}

/// `keys add DIR ID...`: the bundles of more agents, signed by the keystore's authority.
pub fn add(dir: &Path, ids: &[u32]) -> Result<Made, KeysError> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path).map_err(|source| KeysError::Io { path, source })
    };
    let (ca_pem, ca_key) = (read("ca.pem")?, read("ca-key.pem")?);
    let key = KeyPair::from_pem(&ca_key).map_err(cert("the authority"))?;
    // the same name, key usages and key identifier as the authority's own certificate:
    // what the agents' certificates name as their issuer
    let issuer = Issuer::new(ca_params(), key);
    let mut bundles = Vec::new();
    for &id in ids {
        if !(1..=MAX_KEYS).contains(&id) {
            return Err(KeysError::Id(id));
        }
        bundles.push(agent_bundle(dir, &issuer, &ca_pem, id)?);
    }
    Ok(Made { bundles })
}

/// The authority's parameters (the same whenever they are made).
fn ca_params() -> CertificateParams {
    let mut p = CertificateParams::default();
    p.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    p.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    p.distinguished_name = name(CA_NAME);
    p
}

fn name(cn: &str) -> DistinguishedName {
    let mut d = DistinguishedName::new();
    d.push(DnType::CommonName, cn);
    d
}

fn cert(who: &str) -> impl FnOnce(rcgen::Error) -> KeysError + '_ {
    move |source| KeysError::Certificate {
        who: who.to_string(),
        source,
    }
}

/// The world's bundle: a server certificate for `hosts` (addresses or names).
fn world_bundle(
    dir: &Path,
    issuer: &Issuer<'_, KeyPair>,
    ca_pem: &str,
    hosts: &[String],
    agents: u32,
) -> Result<PathBuf, KeysError> {
    let mut p = CertificateParams::new(hosts.to_vec()).map_err(cert("the world"))?;
    p.distinguished_name = name(WORLD_NAME);
    p.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth];
    let info = BundleInfo {
        role: Role::World,
        cn: WORLD_NAME.into(),
    };
    let acl = access::policy("*", 1..=agents);
    bundle(
        dir.join("world"),
        p,
        issuer,
        ca_pem,
        &info,
        |ca, cert, key| {
            serde_json::json!({
                "mode": "peer",
                "scouting": { "multicast": { "enabled": false } },
                "transport": { "link": { "tls": {
                    "root_ca_certificate_base64": ca,
                    "listen_certificate_base64": cert,
                    "listen_private_key_base64": key,
                    "enable_mtls": true,
                } } },
                "access_control": acl,
            })
        },
    )
}

/// Agent `id`'s bundle: a client certificate of common name `tether-agent-<id>`.
fn agent_bundle(
    dir: &Path,
    issuer: &Issuer<'_, KeyPair>,
    ca_pem: &str,
    id: AgentId,
) -> Result<PathBuf, KeysError> {
    let who = agent_name(id);
    let mut p = CertificateParams::new(Vec::<String>::new()).map_err(cert(&who))?;
    p.distinguished_name = name(&who);
    p.extended_key_usages = vec![ExtendedKeyUsagePurpose::ClientAuth];
    let info = BundleInfo {
        role: Role::Agent { id },
        cn: who,
    };
    bundle(
        dir.join(format!("agent-{id}")),
        p,
        issuer,
        ca_pem,
        &info,
        |ca, cert, key| {
            serde_json::json!({
                "mode": "peer",
                "scouting": { "multicast": { "enabled": false } },
                "listen": { "endpoints": [] },
                "transport": { "link": { "tls": {
                    "root_ca_certificate_base64": ca,
                    "connect_certificate_base64": cert,
                    "connect_private_key_base64": key,
                    "enable_mtls": true,
                } } },
            })
        },
    )
}

/// Writes one bundle folder `at`: its certificate of `params` signed by `issuer`, its key,
/// the authority's certificate, `bundle.json`, and `zenoh.json5` from `zenoh(ca, cert, key)`
/// (each base64 of its PEM).
fn bundle(
    at: PathBuf,
    params: CertificateParams,
    issuer: &Issuer<'_, KeyPair>,
    ca_pem: &str,
    info: &BundleInfo,
    zenoh: impl FnOnce(String, String, String) -> serde_json::Value,
) -> Result<PathBuf, KeysError> {
    use base64::Engine;
    if std::fs::symlink_metadata(&at).is_ok() {
        return Err(KeysError::Exists { path: at });
    }
    let key = KeyPair::generate().map_err(cert(&info.cn))?;
    let certificate = params.signed_by(&key, issuer).map_err(cert(&info.cn))?;
    let (cert_pem, key_pem) = (certificate.pem(), key.serialize_pem());
    make_dir(&at)?;
    write(&at.join("ca.pem"), ca_pem.as_bytes(), 0o644)?;
    write(&at.join("cert.pem"), cert_pem.as_bytes(), 0o644)?;
    write(&at.join("key.pem"), key_pem.as_bytes(), 0o600)?;
    let json = serde_json::to_string_pretty(info).expect("a bundle's info encodes");
    write(&at.join(BUNDLE_FILE), (json + "\n").as_bytes(), 0o644)?;
    let b64 = |pem: &str| base64::engine::general_purpose::STANDARD.encode(pem);
    let config = zenoh(b64(ca_pem), b64(&cert_pem), b64(&key_pem));
    let text = serde_json::to_string_pretty(&config).expect("a configuration encodes");
    write(&at.join("zenoh.json5"), (text + "\n").as_bytes(), 0o600)?;
    Ok(at)
}

fn make_dir(dir: &Path) -> Result<(), KeysError> {
    std::fs::DirBuilder::new()
        .mode(0o700)
        .create(dir)
        .map_err(|source| match source.kind() {
            std::io::ErrorKind::AlreadyExists => KeysError::Exists {
                path: dir.to_path_buf(),
            },
            _ => KeysError::Io {
                path: dir.to_path_buf(),
                source,
            },
        })
}

/// A new file (never one that exists) of `mode`.
fn write(path: &Path, bytes: &[u8], mode: u32) -> Result<(), KeysError> {
    let io = |source| KeysError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(mode)
        .open(path)
        .map_err(io)?;
    f.write_all(bytes).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::MetadataExt;
    use tether_common::ipc::zenoh::bundle::Bundle;

    #[test]
    fn a_keystore_holds_the_world_and_every_agent_and_is_never_overwritten() {
        let dir = std::env::temp_dir().join(format!("tether-keys-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let made = init(&dir, 3, &["127.0.0.1".into(), "localhost".into()]).unwrap();
        assert_eq!(made.bundles.len(), 4);
        let world = Bundle::load_for(&dir.join("world"), Role::World).unwrap();
        assert_eq!(world.info.cn, "tether-world");
        let two = Bundle::load_for(&dir.join("agent-2"), Role::Agent { id: 2 }).unwrap();
        assert_eq!(two.info.cn, "tether-agent-2");
        assert!(Bundle::load_for(&dir.join("agent-2"), Role::Agent { id: 3 }).is_err());
        let mode = |p: &Path| std::fs::metadata(p).unwrap().mode() & 0o777;
        assert_eq!(mode(&dir), 0o700);
        assert_eq!(mode(&dir.join("ca-key.pem")), 0o600);
        assert_eq!(mode(&dir.join("agent-2/key.pem")), 0o600);
        // zenoh reads each bundle's configuration
        for b in ["world", "agent-1"] {
            zenoh::Config::from_file(dir.join(b).join("zenoh.json5")).unwrap();
        }
        assert!(matches!(init(&dir, 3, &[]), Err(KeysError::Exists { .. })));
        add(&dir, &[4]).unwrap();
        assert!(dir.join("agent-4/cert.pem").exists());
        assert!(matches!(add(&dir, &[4]), Err(KeysError::Exists { .. })));
        assert!(matches!(add(&dir, &[0]), Err(KeysError::Id(0))));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
