//! The command line: `tagsight serve | token | demo | eval | inspect | healthcheck | openapi |
//! backup`.

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::app::{RATE_PER_ADDRESS, RATE_PER_TOKEN, STREAM_CAPS, STREAM_THREADS, Settings};
use crate::auth::Role;
use crate::cluster::NatsUrl;
use crate::events::DEFAULT_STREAM_RATE_HZ;
use crate::ingest::network::{BadNetwork, Network, Networks};
use crate::limits::{RateLimit, StreamCaps};
use crate::mqtt::MqttTarget;
use crate::store::{Database, TextEnum};

#[derive(Debug, Parser)]
#[command(
    name = "tagsight",
    version,
    about = "Finds RFID-tagged objects indoors with RSSI fingerprints and an RGB-D camera"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the HTTP and WebSocket server.
    Serve(Box<ServeArgs>),
    /// GET /healthz of a running server; exits 0 when it answers ok, 1 otherwise.
    Healthcheck {
        /// The server's base URL.
        #[arg(long, env = "TAGSIGHT_URL", default_value = "http://127.0.0.1:8080")]
        url: String,
    },
    /// Print the OpenAPI document (what openapi.yaml holds).
    Openapi,
    /// Write a consistent copy of a SQLite database, even one a server is writing, to a new
    /// file (for PostgreSQL, use pg_dump).
    Backup {
        /// The SQLite database to copy.
        #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
        database: Database,
        /// The copy; it must not exist yet.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run the server on a temporary database with a live simulated site.
    Demo {
        #[arg(long, env = "TAGSIGHT_BIND", default_value = "127.0.0.1:8080")]
        bind: SocketAddr,
        /// Seeds the simulated room, survey and walk.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Reproduce the paper's experiments on the simulator: report.md, report.json and plots.
    Eval {
        /// Seeds the room, the samples and every query.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Many seeds, e.g. `1-30` or `11,12,20-25`: a report per seed in OUT/seed-N and the
        /// aggregate in OUT/seeds.md, seeds.csv and seeds.json. Seeds 11-30 are held out.
        #[arg(long, conflicts_with = "seed")]
        seeds: Option<crate::eval::seeds::SeedList>,
        /// A smoke run: a quarter of the samples, validation frames and Table II positions.
        #[arg(long)]
        quick: bool,
        /// How the detector searches frames: `exact` (OpenCV's pyramid) or `fast` (one exact
        /// octave, the levels between approximated).
        #[arg(long, default_value = "exact")]
        pyramid: crate::vision::PyramidMode,
        /// Where the report is written (created if missing).
        #[arg(long, default_value = "eval-out")]
        out: PathBuf,
    },
    /// Tools for installers and developers.
    #[command(subcommand)]
    Inspect(Inspect),
    /// API tokens: create (printed once), list, revoke.
    #[command(subcommand)]
    Token(TokenCommand),
}

#[derive(Debug, Subcommand)]
pub enum TokenCommand {
    /// Create a token; it is printed once, as the last line of stdout, and stored hashed.
    Create {
        /// A SQLite file or sqlite:// URL, or a postgres:// URL.
        #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
        database: Database,
        /// admin, installer, device (one site), viewer or metrics (/metrics only).
        #[arg(long, value_parser = parse_role)]
        role: Role,
        /// A unique label, e.g. the device or person it is for.
        #[arg(long)]
        name: String,
        /// The site a device token may feed (device tokens only).
        #[arg(long)]
        site: Option<i64>,
    },
    /// List tokens (never the tokens themselves).
    List {
        /// A SQLite file or sqlite:// URL, or a postgres:// URL.
        #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
        database: Database,
    },
    /// Revoke a token by name; it stops working at once, also on a running server.
    Revoke {
        /// A SQLite file or sqlite:// URL, or a postgres:// URL.
        #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
        database: Database,
        #[arg(long)]
        name: String,
    },
}

fn parse_role(text: &str) -> Result<Role, String> {
    Role::from_text(text).ok_or_else(|| {
        let all: Vec<&str> = Role::ALL.iter().map(|r| r.as_str()).collect();
        format!("{text:?} is not a role: use one of {}", all.join(", "))
    })
}

/// A comma-separated list option, empty items dropped.
fn parse_list(text: &str) -> Result<Vec<String>, String> {
    Ok(text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_owned)
        .collect())
}

#[derive(Debug, Subcommand)]
pub enum Inspect {
    /// Print an image's dense HOG descriptors as JSON, in OpenCV compute() order.
    Hog {
        image: PathBuf,
        /// Detector window, WIDTHxHEIGHT pixels.
        #[arg(long, default_value = "32x80", value_parser = parse_window)]
        window: (usize, usize),
        /// Window stride in pixels.
        #[arg(long, default_value_t = 8)]
        stride: usize,
    },
    /// Connect to an LLRP reader and print its tag reads, for checking antennas.
    Llrp {
        /// HOST or HOST:PORT (port 5084 by default).
        target: String,
        /// How long to listen.
        #[arg(long, default_value_t = 10)]
        seconds: u64,
    },
}

fn parse_window(text: &str) -> Result<(usize, usize), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{text:?} is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("{v:?} is not a whole number of pixels"))
    };
    Ok((parse(w)?, parse(h)?))
}

#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "TAGSIGHT_BIND", default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// A SQLite file (created if missing) or sqlite:// URL, or a postgres://USER@HOST/DATABASE
    /// URL for PostgreSQL.
    #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
    pub database: Database,
    /// Host names clients use to reach the server (comma-separated or repeated), beyond
    /// loopback names and the server's own addresses; other Host headers get 403.
    #[arg(long = "allowed-host", env = "TAGSIGHT_ALLOWED_HOSTS", value_parser = parse_list, action = clap::ArgAction::Append)]
    pub allowed_hosts: Vec<Vec<String>>,
    /// Origins (scheme://host[:port]) whose pages may call the API; CORS is off without one.
    #[arg(long = "cors-origin", env = "TAGSIGHT_CORS_ORIGINS", value_parser = parse_list, action = clap::ArgAction::Append)]
    pub cors_origins: Vec<Vec<String>>,
    /// Address ranges LLRP devices may be in (CIDR); private and loopback ranges by default.
    #[arg(long = "device-network", env = "TAGSIGHT_DEVICE_NETWORKS", value_parser = parse_list, action = clap::ArgAction::Append)]
    pub device_networks: Vec<Vec<String>>,
    /// Flushes per second to each WebSocket client: at most this many updates per object and
    /// per camera; a slow client skips to the latest state.
    #[arg(long, env = "TAGSIGHT_STREAM_RATE_HZ", default_value_t = DEFAULT_STREAM_RATE_HZ, value_parser = parse_stream_rate)]
    pub stream_rate_hz: f64,
    /// Threads of their own for WebSocket clients, so fan-out never delays requests; 0 runs
    /// them on the server's threads.
    #[arg(long, env = "TAGSIGHT_STREAM_THREADS", default_value_t = STREAM_THREADS)]
    pub stream_threads: usize,
    /// Most WebSocket clients open at once.
    #[arg(long, env = "TAGSIGHT_MAX_STREAMS", default_value_t = STREAM_CAPS.global)]
    pub max_streams: usize,
    /// Most WebSocket clients open at once from one address.
    #[arg(long, env = "TAGSIGHT_MAX_STREAMS_PER_ADDRESS", default_value_t = STREAM_CAPS.per_address)]
    pub max_streams_per_address: usize,
    /// Requests per second one address may sustain (twice that as a burst); 0 turns it off.
    #[arg(long, env = "TAGSIGHT_RATE_PER_ADDRESS", default_value_t = RATE_PER_ADDRESS.per_second, value_parser = parse_request_rate)]
    pub rate_per_address: f64,
    /// Requests per second one token may sustain (twice that as a burst); 0 turns it off.
    #[arg(long, env = "TAGSIGHT_RATE_PER_TOKEN", default_value_t = RATE_PER_TOKEN.per_second, value_parser = parse_request_rate)]
    pub rate_per_token: f64,
    /// An MQTT broker to publish locations to, with Home Assistant discovery:
    /// mqtt://[user:password@]host[:port] or mqtts://…, with ?ca_file=PATH for a private CA.
    #[arg(long = "mqtt-url", env = "TAGSIGHT_MQTT_URL")]
    pub mqtt_url: Option<MqttTarget>,
    /// A NATS server with JetStream shared by a cluster of instances on one database:
    /// nats://host[:port] or tls://host[:port]. Each site then runs on one instance at a time
    /// and every instance answers for every site.
    #[arg(long = "nats-url", env = "TAGSIGHT_NATS_URL")]
    pub nats_url: Option<NatsUrl>,
}

fn parse_stream_rate(text: &str) -> Result<f64, String> {
    let rate: f64 = text
        .parse()
        .map_err(|_| format!("{text:?} is not a number"))?;
    crate::events::stream_rate(rate).map_err(|e| e.to_string())
}

fn parse_request_rate(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(rate) if rate.is_finite() && rate >= 0.0 => Ok(rate),
        _ => Err(format!(
            "{text:?} is not a rate: requests per second, 0 or more"
        )),
    }
}

/// The burst is twice the sustained rate, as in the defaults.
fn request_limit(per_second: f64) -> RateLimit {
    RateLimit {
        per_second,
        burst: per_second * 2.0,
    }
}

impl ServeArgs {
    /// The server settings these options give, over the defaults.
    pub fn settings(&self) -> Result<Settings, BadNetwork> {
        let flat = |lists: &[Vec<String>]| lists.iter().flatten().cloned().collect::<Vec<_>>();
        let mut settings = Settings {
            allowed_hosts: flat(&self.allowed_hosts),
            cors_origins: flat(&self.cors_origins),
            streams: StreamCaps {
                global: self.max_streams,
                per_address: self.max_streams_per_address,
            },
            stream_rate_hz: self.stream_rate_hz,
            stream_threads: self.stream_threads,
            rate_per_address: request_limit(self.rate_per_address),
            rate_per_token: request_limit(self.rate_per_token),
            mqtt: self.mqtt_url.clone(),
            nats: self.nats_url.clone(),
            ..Settings::default()
        };
        let networks = flat(&self.device_networks);
        if !networks.is_empty() {
            let parsed: Result<Vec<Network>, _> = networks.iter().map(|n| n.parse()).collect();
            settings.device_networks = Networks::new(parsed?);
        }
        Ok(settings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn serve_args(args: &[&str]) -> Result<ServeArgs, clap::Error> {
        let mut argv = vec!["tagsight", "serve"];
        argv.extend_from_slice(args);
        match Cli::try_parse_from(argv)?.command {
            Command::Serve(args) => Ok(*args),
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn serve_defaults_are_the_settings_defaults() {
        let settings = serve_args(&[]).unwrap().settings().unwrap();
        let defaults = Settings::default();
        assert_eq!(settings.streams, defaults.streams);
        assert_eq!(settings.stream_rate_hz, defaults.stream_rate_hz);
        assert_eq!(settings.stream_threads, defaults.stream_threads);
        assert_eq!(settings.rate_per_address, defaults.rate_per_address);
        assert_eq!(settings.rate_per_token, defaults.rate_per_token);
    }

    #[test]
    fn stream_and_rate_options_reach_the_settings() {
        let settings = serve_args(&[
            "--stream-rate-hz",
            "2.5",
            "--max-streams",
            "2000",
            "--max-streams-per-address",
            "1500",
            "--rate-per-address",
            "0",
            "--rate-per-token",
            "50",
            "--stream-threads",
            "0",
        ])
        .unwrap()
        .settings()
        .unwrap();
        assert_eq!(settings.stream_rate_hz, 2.5);
        assert_eq!(
            settings.streams,
            StreamCaps {
                global: 2000,
                per_address: 1500
            }
        );
        assert!(settings.rate_per_address.is_off());
        assert_eq!(settings.rate_per_token.per_second, 50.0);
        assert_eq!(settings.stream_threads, 0);
    }

    #[test]
    fn bad_stream_and_request_rates_are_refused() {
        for bad in [
            &["--stream-rate-hz", "0"][..],
            &["--stream-rate-hz", "fast"],
            &["--rate-per-token", "-1"],
            &["--rate-per-address", "inf"],
        ] {
            assert!(serve_args(bad).is_err(), "{bad:?}");
        }
    }
}
