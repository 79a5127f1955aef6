//! Where the broker is: `mqtt://[user[:password]@]host[:port]` or `mqtts://…`, and for a broker
//! whose certificate a private CA signed (a home broker's usually is),
//! `mqtts://host?ca_file=/path/ca.pem`.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use rustls::pki_types::CertificateDer;
use rustls::pki_types::pem::PemObject;

/// The broker's address and credentials, from `--mqtt-url`.
#[derive(Clone, PartialEq, Eq)]
pub struct MqttTarget {
    pub tls: bool,
    pub host: String,
    pub port: u16,
    pub username: Option<String>,
    pub password: Option<String>,
    /// PEM certificates trusted besides the system's roots.
    pub ca_file: Option<PathBuf>,
}

/// Never prints the password, so the settings can be logged.
impl std::fmt::Debug for MqttTarget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MqttTarget")
            .field("tls", &self.tls)
            .field("host", &self.host)
            .field("port", &self.port)
            .field("username", &self.username)
            .field("password", &self.password.as_ref().map(|_| "REDACTED"))
            .field("ca_file", &self.ca_file)
            .finish()
    }
}

impl std::fmt::Display for MqttTarget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let scheme = if self.tls { "mqtts" } else { "mqtt" };
        write!(f, "{scheme}://{}:{}", self.host, self.port)
    }
}

/// The certificates of a PEM file, at least one.
pub fn load_ca_file(path: &Path) -> Result<Vec<CertificateDer<'static>>, String> {
    let certs: Vec<CertificateDer<'static>> = CertificateDer::pem_file_iter(path)
        .and_then(|certs| certs.collect())
        .map_err(|e| format!("ca_file {}: {e}", path.display()))?;
    if certs.is_empty() {
        return Err(format!(
            "ca_file {} holds no PEM certificate",
            path.display()
        ));
    }
    Ok(certs)
}

/// The query of a broker URL: `ca_file=PATH` is the only key.
fn ca_file_of(url: &str, query: Option<&str>, tls: bool) -> Result<Option<PathBuf>, String> {
    let mut ca_file = None;
    for pair in query
        .into_iter()
        .flat_map(|q| q.split('&'))
        .filter(|p| !p.is_empty())
    {
        match pair.split_once('=') {
            Some(("ca_file", path)) if !path.is_empty() => {
                ca_file = Some(PathBuf::from(percent_decode(path)?));
            }
            _ => {
                return Err(format!(
                    "{url:?}: {pair:?} is not a broker option (the one there is: ca_file=PATH)"
                ));
            }
        }
    }
    if let Some(path) = &ca_file {
        if !tls {
            return Err(format!("{url:?}: ca_file needs mqtts://"));
        }
        load_ca_file(path)?;
    }
    Ok(ca_file)
}

/// MQTT's registered ports.
pub const MQTT_PORT: u16 = 1883;
pub const MQTTS_PORT: u16 = 8883;

/// `%40` and friends in a user name or password, as URLs spell them.
fn percent_decode(text: &str) -> Result<String, String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = text
                .get(i + 1..i + 3)
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("{text:?} has a % not followed by two hex digits"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("{text:?} does not decode to UTF-8"))
}

impl FromStr for MqttTarget {
    type Err = String;

    fn from_str(url: &str) -> Result<Self, String> {
        let (scheme, rest) = url
            .split_once("://")
            .ok_or_else(|| format!("{url:?} is not a URL: use mqtt://host[:port]"))?;
        let tls = match scheme.to_ascii_lowercase().as_str() {
            "mqtt" | "tcp" => false,
            "mqtts" | "ssl" => true,
            other => {
                return Err(format!(
                    "{other:?} is not an MQTT scheme: use mqtt:// or mqtts://"
                ));
            }
        };
        let authority = rest.split(['/', '?']).next().unwrap_or("");
        let ca_file = ca_file_of(url, rest.split_once('?').map(|(_, q)| q), tls)?;
        let (userinfo, hostport) = match authority.rsplit_once('@') {
            Some((userinfo, hostport)) => (Some(userinfo), hostport),
            None => (None, authority),
        };
        let (username, password) = match userinfo {
            Some(info) => {
                let (user, pass) = match info.split_once(':') {
                    Some((user, pass)) => (user, Some(pass)),
                    None => (info, None),
                };
                (
                    Some(percent_decode(user)?),
                    pass.map(percent_decode).transpose()?,
                )
            }
            None => (None, None),
        };
        let (host, port) = if let Some(v6) = hostport.strip_prefix('[') {
            let (host, after) = v6
                .split_once(']')
                .ok_or_else(|| format!("{url:?}: an IPv6 address needs its closing ]"))?;
            (host, after.strip_prefix(':'))
        } else {
            match hostport.rsplit_once(':') {
                Some((host, port)) => (host, Some(port)),
                None => (hostport, None),
            }
        };
        if host.is_empty() {
            return Err(format!("{url:?} names no host"));
        }
        let port = match port {
            Some(port) => port
                .parse::<u16>()
                .ok()
                .filter(|&p| p != 0)
                .ok_or_else(|| format!("{url:?}: {port:?} is not a port (1-65535)"))?,
            None if tls => MQTTS_PORT,
            None => MQTT_PORT,
        };
        Ok(Self {
            tls,
            host: host.to_owned(),
            port,
            username,
            password,
            ca_file,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_with_and_without_credentials() {
        let plain: MqttTarget = "mqtt://broker.lan".parse().unwrap();
        assert_eq!(
            (plain.tls, plain.host.as_str(), plain.port),
            (false, "broker.lan", 1883)
        );
        assert_eq!(plain.username, None);
        let secure: MqttTarget = "mqtts://ha:p%40ss:w@10.0.0.2:8884/".parse().unwrap();
        assert_eq!(
            (secure.tls, secure.host.as_str(), secure.port),
            (true, "10.0.0.2", 8884)
        );
        assert_eq!(secure.username.as_deref(), Some("ha"));
        assert_eq!(secure.password.as_deref(), Some("p@ss:w"));
        assert!(
            !format!("{secure:?}").contains("p@ss"),
            "the password is not logged"
        );
        assert_eq!(secure.to_string(), "mqtts://10.0.0.2:8884");
        let v6: MqttTarget = "mqtts://[::1]".parse().unwrap();
        assert_eq!((v6.host.as_str(), v6.port), ("::1", 8883));
        for bad in [
            "broker:1883",
            "http://broker",
            "mqtt://",
            "mqtt://b:0",
            "mqtt://b:x",
            "mqtt://u:%zz@b",
        ] {
            assert!(bad.parse::<MqttTarget>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_private_ca_is_read_when_the_url_is_parsed() {
        let dir = tempfile::tempdir().unwrap();
        let empty = dir.path().join("empty.pem");
        std::fs::write(&empty, "not a certificate\n").unwrap();
        let missing = dir.path().join("missing.pem");
        let cases = [
            (
                format!("mqtts://b?ca_file={}", empty.display()),
                "holds no PEM certificate",
            ),
            (
                format!("mqtts://b?ca_file={}", missing.display()),
                "missing.pem",
            ),
            (
                format!("mqtt://b?ca_file={}", empty.display()),
                "needs mqtts://",
            ),
            ("mqtts://b?cafile=x".to_owned(), "not a broker option"),
        ];
        for (url, why) in cases {
            let error = url.parse::<MqttTarget>().unwrap_err();
            assert!(error.contains(why), "{url}: {error}");
        }
        let plain: MqttTarget = "mqtts://b".parse().unwrap();
        assert_eq!(plain.ca_file, None);
    }
}
