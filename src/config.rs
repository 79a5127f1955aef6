//! The command line: `tagsight serve | demo | eval | inspect | healthcheck | openapi | backup`.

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
        /// Where the report is written (created if missing).
        #[arg(long, default_value = "eval-out")]
        out: PathBuf,
    },
    /// Tools for installers and developers.
    #[command(subcommand)]
    Inspect(Inspect),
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
}
