//! The command line: `tagsight serve | demo | eval | inspect | healthcheck | openapi`.

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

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
}

#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "TAGSIGHT_BIND", default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// SQLite database file, created if missing.
    #[arg(long, env = "TAGSIGHT_DATABASE", default_value = "tagsight.db")]
    pub database: PathBuf,
}
