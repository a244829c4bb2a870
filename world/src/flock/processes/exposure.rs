//! Who may reach a world that listens over Zenoh: a world on loopback, or with mutual TLS,
//! starts; one that would listen beyond loopback without it needs `--insecure`.

use super::StartError;
use tether_common::ipc::zenoh::ZenohSettings;

/// Whether the world may listen as `settings` say: on loopback, or with mutual TLS, or when
/// `insecure` accepts that anyone who reaches the endpoint can join (said on stderr).
pub(super) fn exposure(settings: &ZenohSettings, insecure: bool) -> Result<(), StartError> {
    let endpoint = settings.endpoint.clone();
    if settings.keys.is_some() && !endpoint.starts_with("tls/") {
        return Err(StartError::KeysNeedTls { endpoint });
    }
    if is_loopback(&endpoint) || settings.mutual_tls() {
        return Ok(());
    }
    if !insecure {
        return Err(StartError::Exposed { endpoint });
    }
    eprintln!(
        "tether-world: listening on {endpoint} without mutual TLS (--insecure): any host that \
         reaches it can read and forge this run's messages"
    );
    Ok(())
}

/// Whether an endpoint (`tcp/HOST:PORT`, `tls/[IPv6]:PORT`) names a host of the loopback
/// range (127.0.0.0/8, ::1, localhost).
pub fn is_loopback(endpoint: &str) -> bool {
    let address = endpoint.split_once('/').map_or(endpoint, |(_, a)| a);
    let address = address.split('#').next().unwrap_or_default();
    let host = match address.rsplit_once(':') {
        Some((host, _port)) => host.trim_start_matches('[').trim_end_matches(']'),
        None => address,
    };
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}
