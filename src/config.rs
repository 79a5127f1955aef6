//! The command line: `tagsight serve | token | demo | eval | inspect | healthcheck | openapi |
//! backup`.

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::app::Settings;
use crate::auth::Role;
use crate::ingest::network::{BadNetwork, Network, Networks};
use crate::mqtt::MqttTarget;
use crate::store::TextEnum;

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
    Serve(ServeArgs),
    /// GET /healthz of a running server; exits 0 when it answers ok, 1 otherwise.
    Healthcheck {
        /// The server's base URL.
        #[arg(long, env = "TAGSIGHT_URL", default_value = "http://127.0.0.1:8080")]
        url: String,
    },
    /// Print the OpenAPI document (what openapi.yaml holds).
    Openapi,
    /// Write a consistent copy of a database, even one a server is writing, to a new file.
    Backup {
        /// The database to copy.
        #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
        database: PathBuf,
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
        #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
        database: PathBuf,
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
        #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
        database: PathBuf,
    },
    /// Revoke a token by name; it stops working at once, also on a running server.
    Revoke {
        #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
        database: PathBuf,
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
    /// SQLite database file, created if missing.
    #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
    pub database: PathBuf,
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
    /// An MQTT broker to publish locations to, with Home Assistant discovery:
    /// mqtt://[user:password@]host[:port] or mqtts://….
    #[arg(long = "mqtt-url", env = "TAGSIGHT_MQTT_URL")]
    pub mqtt_url: Option<MqttTarget>,
}

impl ServeArgs {
    /// The server settings these options give, over the defaults.
    pub fn settings(&self) -> Result<Settings, BadNetwork> {
        let flat = |lists: &[Vec<String>]| lists.iter().flatten().cloned().collect::<Vec<_>>();
        let mut settings = Settings {
            allowed_hosts: flat(&self.allowed_hosts),
            cors_origins: flat(&self.cors_origins),
            mqtt: self.mqtt_url.clone(),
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
