//! Two `tagsight serve --nats-url` processes on one database and a NATS server of the test's
//! own (`nats-server -js` on a free port): readings posted to one instance reach the other's
//! WebSocket clients, and after a kill -9 of the site's owner the survivor takes the site over
//! and locates its objects within 5 s. Reader devices and survey captures work through either
//! instance, and an LLRP reader's session follows the site's lease.

use std::net::TcpListener;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use async_nats::jetstream;
use futures_util::StreamExt;
use reqwest::StatusCode;
use serde_json::{Value, json};
use tagsight::cluster::{lease, wire};
use tagsight::store::ScratchSchema;
use tempfile::TempDir;

#[path = "support/listening.rs"]
mod listening;
#[path = "support/llrp_emulator.rs"]
mod llrp_emulator;

/// One cluster at a time: each test times a takeover against its 5 s bound, and two clusters of
/// debug builds sharing the cores would measure the machine instead.
static ONE_CLUSTER_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

/// A child process killed (SIGKILL) and reaped when dropped.
struct Process(Child);

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .expect("a free port")
        .local_addr()
        .unwrap()
        .port()
}

fn nats_server_binary() -> PathBuf {
    let on_path = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|dir| dir.join("nats-server"))
            .find(|p| p.is_file())
    });
    on_path
        .or_else(|| Some(PathBuf::from("/usr/sbin/nats-server")).filter(|p| p.is_file()))
        .expect("nats-server is installed (Debian's nats-server; .ci/run installs it)")
}

/// A NATS server with JetStream in a directory of its own.
struct Nats {
    url: String,
    _process: Process,
}

async fn start_nats(dir: &TempDir) -> Nats {
    let port = free_port();
    let store = dir.path().join("nats");
    let child = Command::new(nats_server_binary())
        .args(["-a", "127.0.0.1", "-p", &port.to_string(), "-js", "-sd"])
        .arg(&store)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("nats-server starts");
    let process = Process(child);
    let url = format!("nats://127.0.0.1:{port}");
    let deadline = Instant::now() + Duration::from_secs(10);
    while async_nats::connect(&url).await.is_err() {
        assert!(Instant::now() < deadline, "nats-server did not come up");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    Nats {
        url,
        _process: process,
    }
}

/// One `tagsight serve` process.
struct Instance {
    base: String,
    pid: u32,
    process: Process,
}

fn start_instance(database: &str, nats: &str) -> Instance {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tagsight"))
        .args(["serve", "--bind", "127.0.0.1:0", "--database", database])
        .args(["--nats-url", nats, "--rate-per-address", "0"])
        .env(
            "RUST_LOG",
            std::env::var("CLUSTER_TEST_LOG")
                .unwrap_or_else(|_| "warn,tagsight::cluster=info".into()),
        )
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("tagsight starts");
    let base = listening::listening_url(&mut child);
    Instance {
        base,
        pid: child.id(),
        process: Process(child),
    }
}

impl Instance {
    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    fn ws_url(&self, path: &str) -> String {
        self.url(path).replacen("http://", "ws://", 1)
    }
}

async fn post(client: &reqwest::Client, url: String, body: Value) -> Value {
    let response = client.post(&url).json(&body).send().await.unwrap();
    let status = response.status();
    let text = response.text().await.unwrap();
    assert!(status.is_success(), "POST {url}: {status} {text}");
    serde_json::from_str(&text).unwrap()
}

/// A surveyed site with two readers and two tagged objects; returns (site, guitar, chair).
async fn set_up(client: &reqwest::Client, at: &Instance) -> (i64, i64, i64) {
    let site = post(
        client,
        at.url("/api/v1/sites"),
        json!({"name": "ward", "width_m": 4.0, "length_m": 3.0}),
    )
    .await["id"]
        .as_i64()
        .unwrap();
    for (name, x) in [("r1", 0.0), ("r2", 4.0)] {
        post(
            client,
            at.url(&format!("/api/v1/sites/{site}/readers")),
            json!({"name": name, "x": x, "y": 0.0, "z": 1.0}),
        )
        .await;
    }
    for (x, y, r1, r2) in [
        (0.0, 0.0, -40.0, -80.0),
        (2.0, 0.0, -60.0, -60.0),
        (0.0, 2.0, -60.0, -85.0),
        (2.0, 2.0, -70.0, -70.0),
    ] {
        post(
            client,
            at.url(&format!("/api/v1/sites/{site}/fingerprints")),
            json!({"x": x, "y": y, "rssi": {"r1": r1, "r2": r2}}),
        )
        .await;
    }
    let mut objects = Vec::new();
    for (name, epc) in [("guitar", "E1"), ("chair", "E2")] {
        let object = post(
            client,
            at.url(&format!("/api/v1/sites/{site}/objects")),
            json!({"name": name, "tags": [epc], "width_m": 0.4, "height_m": 1.0}),
        )
        .await;
        objects.push(object["id"].as_i64().unwrap());
    }
    (site, objects[0], objects[1])
}

/// Two seconds of readings of `epc` at RSSI (r1, r2), ending now: enough to close windows.
fn readings(epc: &str, (r1, r2): (f64, f64)) -> Value {
    let now = chrono::Utc::now();
    let readings: Vec<Value> = (0..20)
        .flat_map(|i| {
            let at = (now - chrono::Duration::milliseconds(2_000 - i * 100))
                .to_rfc3339_opts(chrono::SecondsFormat::Millis, true);
            [
                json!({"epc": epc, "reader": "r1", "rssi_dbm": r1, "timestamp": at}),
                json!({"epc": epc, "reader": "r2", "rssi_dbm": r2, "timestamp": at}),
            ]
        })
        .collect();
    json!({ "readings": readings })
}

/// RSSI at the survey's (0, 0) and (2, 2).
const NEAR_R1: (f64, f64) = (-41.0, -79.0);
const FAR_CORNER: (f64, f64) = (-70.0, -70.0);

/// The instance names in the lease bucket, and the site's owner if it has one.
async fn leases(kv: &jetstream::kv::Store, site: i64) -> (Vec<String>, Option<String>) {
    let mut names = Vec::new();
    let mut keys = kv.keys().await.unwrap();
    while let Some(key) = keys.next().await {
        if let Some(name) = key.unwrap().strip_prefix(wire::NODE_KEY_PREFIX) {
            names.push(name.to_owned());
        }
    }
    let owner = kv
        .get(wire::site_key(site))
        .await
        .unwrap()
        .map(|v| String::from_utf8(v.to_vec()).unwrap());
    (names, owner)
}

/// Waits until both instances are present and the site is held by its preferred instance
/// (where it stays); returns the owner's pid.
async fn settled_owner(kv: &jetstream::kv::Store, site: i64, pids: [u32; 2]) -> u32 {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let (names, owner) = leases(kv, site).await;
        let pid_of = |name: &str| name.split('-').next().and_then(|p| p.parse::<u32>().ok());
        let live: std::collections::BTreeSet<String> = names
            .into_iter()
            .filter(|n| pid_of(n).is_some_and(|p| pids.contains(&p)))
            .collect();
        let settled = owner.filter(|owner| {
            live.len() == 2 && lease::preferred(site, &live) == Some(owner.as_str())
        });
        if let Some(owner) = settled {
            return pid_of(&owner).unwrap();
        }
        assert!(Instant::now() < deadline, "the site's lease never settled");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn stream(at: &Instance, site: i64) -> Socket {
    let (socket, _) =
        tokio_tungstenite::connect_async(at.ws_url(&format!("/api/v1/sites/{site}/stream")))
            .await
            .expect("the stream opens");
    socket
}

/// The next location event for `object` on the socket, within `limit`.
async fn location_event(socket: &mut Socket, object: i64, limit: Duration) -> Value {
    tokio::time::timeout(limit, async {
        while let Some(message) = socket.next().await {
            let message = message.expect("the stream stays open");
            let Ok(text) = message.to_text() else {
                continue;
            };
            let Ok(event) = serde_json::from_str::<Value>(text) else {
                continue;
            };
            if event["type"] == "location" && event["object_id"] == object {
                return event;
            }
        }
        panic!("the stream ended");
    })
    .await
    .unwrap_or_else(|_| panic!("no location event for object {object} within {limit:?}"))
}

/// Where the database lives: PostgreSQL when the tests are given a server, else a SQLite
/// file both processes open.
async fn database(dir: &TempDir) -> (String, Option<ScratchSchema>) {
    match std::env::var("TAGSIGHT_TEST_POSTGRES_URL")
        .ok()
        .filter(|u| !u.is_empty())
    {
        Some(server) => {
            let schema = ScratchSchema::create(&server)
                .await
                .expect("a scratch schema");
            let tagsight::store::Database::Postgres(url) = schema.database() else {
                unreachable!("a scratch schema is on PostgreSQL")
            };
            (url, Some(schema))
        }
        None => (dir.path().join("tagsight.db").display().to_string(), None),
    }
}

/// Two instances on one database and NATS server of their own, with `set_up`'s site held by its
/// preferred instance. Fields drop in order: the instances before the server and the files, so
/// a test that takes the fields out binds the last three too.
struct TwoInstances {
    a: Instance,
    b: Instance,
    client: reqwest::Client,
    kv: jetstream::kv::Store,
    site: i64,
    guitar: i64,
    chair: i64,
    /// The pid of the site's owner.
    owner: u32,
    _nats: Nats,
    _schema: Option<ScratchSchema>,
    _dir: TempDir,
}

async fn two_instances() -> TwoInstances {
    let dir = tempfile::tempdir().unwrap();
    let nats = start_nats(&dir).await;
    let (database, schema) = database(&dir).await;
    let client = reqwest::Client::new();
    let a = start_instance(&database, &nats.url);
    let (site, guitar, chair) = set_up(&client, &a).await;
    let b = start_instance(&database, &nats.url);
    let kv = jetstream::new(async_nats::connect(&nats.url).await.unwrap())
        .get_key_value(wire::LEASE_BUCKET)
        .await
        .expect("the instances made the lease bucket");
    let owner = settled_owner(&kv, site, [a.pid, b.pid]).await;
    TwoInstances {
        a,
        b,
        client,
        kv,
        site,
        guitar,
        chair,
        owner,
        _nats: nats,
        _schema: schema,
        _dir: dir,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_instances_share_a_site_and_the_survivor_of_a_kill_takes_it_over() {
    let _alone = ONE_CLUSTER_AT_A_TIME.lock().await;
    let TwoInstances {
        a,
        b,
        client,
        kv,
        site,
        guitar,
        chair,
        owner,
        _nats,
        _schema,
        _dir,
    } = two_instances().await;

    // Readings posted to B reach a client of A, and readings posted to A a client of B:
    // whichever owns the site, one direction is forwarded to it and the other relayed from it.
    let mut on_a = stream(&a, site).await;
    let mut on_b = stream(&b, site).await;
    let accepted = post(
        &client,
        b.url(&format!("/api/v1/sites/{site}/readings")),
        readings("E1", NEAR_R1),
    )
    .await;
    assert_eq!(accepted["unknown_epc"], 0, "{accepted}");
    let event = location_event(&mut on_a, guitar, Duration::from_secs(5)).await;
    assert_eq!(event["name"], "guitar");
    assert!(event["x"].as_f64().unwrap() < 1.5, "near r1: {event}");
    location_event(&mut on_b, guitar, Duration::from_secs(5)).await;
    // The guitar moves to the far corner: a new location, from readings posted to A.
    tokio::time::sleep(Duration::from_millis(200)).await;
    post(
        &client,
        a.url(&format!("/api/v1/sites/{site}/readings")),
        readings("E1", FAR_CORNER),
    )
    .await;
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let event = location_event(&mut on_b, guitar, left).await;
        if event["x"].as_f64().unwrap() > 1.0 {
            break;
        }
    }
    // Either instance answers for the object over REST.
    for at in [&a, &b] {
        let response = client
            .get(at.url(&format!("/api/v1/objects/{guitar}/location")))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK, "{}", at.base);
    }
    // The chair has never been heard: nobody can say where it is yet.
    let response = client
        .get(b.url(&format!("/api/v1/objects/{chair}/location")))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::NOT_FOUND);

    // kill -9 the owner; the chair's readings go to the survivor, which is not the owner, so it
    // can only forward them; once the lease lapses it takes the site over, replays them and
    // locates the chair.
    let (mut dead, survivor) = if owner == a.pid { (a, b) } else { (b, a) };
    dead.process.0.kill().expect("kill -9 the owner");
    dead.process.0.wait().unwrap();
    let killed = Instant::now();
    let accepted = post(
        &client,
        survivor.url(&format!("/api/v1/sites/{site}/readings")),
        readings("E2", NEAR_R1),
    )
    .await;
    assert_eq!(
        accepted["accepted"], 40,
        "forwarded, so all counted: {accepted}"
    );
    let located = loop {
        let response = client
            .get(survivor.url(&format!("/api/v1/objects/{chair}/location")))
            .send()
            .await
            .unwrap();
        if response.status() == StatusCode::OK {
            break response.json::<Value>().await.unwrap();
        }
        assert_eq!(response.status(), StatusCode::NOT_FOUND);
        assert!(
            killed.elapsed() < Duration::from_secs(5),
            "the survivor did not locate the chair within 5 s of the kill"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    eprintln!(
        "the survivor located the chair {:?} after the kill: {located}",
        killed.elapsed()
    );
    assert!(located["x"].as_f64().unwrap() < 1.5, "near r1: {located}");
    let (_, owner) = leases(&kv, site).await;
    let survivor_name = owner.expect("the survivor holds the lease");
    assert!(
        survivor_name.starts_with(&format!("{}-", survivor.pid)),
        "{survivor_name}"
    );
}

/// Two seconds of Impinj IoT tag events of `epc` at RSSI (antenna 1, antenna 2), ending now.
fn impinj_events(epc: &str, (r1, r2): (f64, f64)) -> Value {
    let now = chrono::Utc::now();
    let events: Vec<Value> = (0..20)
        .flat_map(|i| {
            let at = (now - chrono::Duration::milliseconds(2_000 - i * 100))
                .to_rfc3339_opts(chrono::SecondsFormat::Millis, true);
            [(1, r1), (2, r2)].map(|(antenna, rssi)| {
                json!({"timestamp": at, "hostname": "r700", "eventType": "tagInventory",
                       "tagInventoryEvent": {"epcHex": epc, "antennaPort": antenna,
                                             "peakRssiCdbm": (rssi * 100.0) as i64}})
            })
        })
        .collect();
    Value::Array(events)
}

async fn get(client: &reqwest::Client, url: String) -> (StatusCode, Value) {
    let response = client.get(&url).send().await.unwrap();
    let status = response.status();
    (status, response.json().await.unwrap_or(Value::Null))
}

/// GETs `url` every 50 ms until `ok` holds for its status and JSON, failing with `what` after
/// `within`; returns that JSON.
async fn poll(
    client: &reqwest::Client,
    url: String,
    within: Duration,
    what: &str,
    ok: impl Fn(StatusCode, &Value) -> bool,
) -> Value {
    let deadline = Instant::now() + within;
    loop {
        let (status, body) = get(client, url.clone()).await;
        if ok(status, &body) {
            return body;
        }
        assert!(
            Instant::now() < deadline,
            "{what} within {within:?}: {status} {body}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

fn connected(status: StatusCode, device: &Value) -> bool {
    status == StatusCode::OK && device["status"] == "connected"
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn device_events_and_survey_captures_reach_the_owner_wherever_they_arrive() {
    let _alone = ONE_CLUSTER_AT_A_TIME.lock().await;
    let cluster = two_instances().await;
    let (client, site, guitar) = (&cluster.client, cluster.site, cluster.guitar);
    let (owner, other) = if cluster.owner == cluster.a.pid {
        (&cluster.a, &cluster.b)
    } else {
        (&cluster.b, &cluster.a)
    };

    // An Impinj reader's webhook lands on the instance that does not run the site: its events
    // are routed to the owner, which locates the guitar from its own tracker.
    let device = post(
        client,
        other.url(&format!("/api/v1/sites/{site}/devices")),
        json!({"name": "r700", "kind": "impinj-iot", "antennas": {"1": "r1", "2": "r2"}}),
    )
    .await["id"]
        .as_i64()
        .unwrap();
    let accepted = post(
        client,
        other.url(&format!("/api/v1/devices/{device}/impinj")),
        impinj_events("e1", NEAR_R1),
    )
    .await;
    assert_eq!(accepted["accepted"], 40, "{accepted}");
    let location = poll(
        client,
        owner.url(&format!("/api/v1/objects/{guitar}/location")),
        Duration::from_secs(5),
        "the owner locates the guitar from events posted to the other instance",
        |status, _| status == StatusCode::OK,
    )
    .await;
    assert!(location["x"].as_f64().unwrap() < 1.5, "near r1: {location}");

    // A survey capture started on the instance that does not run the site counts the tag's
    // readings posted to either instance while it records.
    let capture = post(
        client,
        other.url(&format!("/api/v1/sites/{site}/captures")),
        json!({"epc": "e7", "x": 2.0, "y": 0.0, "duration_ms": 2000}),
    )
    .await["id"]
        .as_i64()
        .unwrap();
    for at in [owner, other] {
        post(
            client,
            at.url(&format!("/api/v1/sites/{site}/readings")),
            readings("E7", (-60.0, -60.0)),
        )
        .await;
    }
    let done = poll(
        client,
        other.url(&format!("/api/v1/sites/{site}/captures/{capture}")),
        Duration::from_secs(10),
        "the capture ends",
        |status, capture| status == StatusCode::OK && capture["status"] != "recording",
    )
    .await;
    assert_eq!(done["status"], "done", "{done}");
    assert_eq!(
        done["reads"], 80,
        "every reading from both instances: {done}"
    );
    let fingerprint = &done["fingerprint"];
    assert_eq!(fingerprint["rssi"]["r1"], -60.0, "{done}");
}

/// Connections established to a listening port on this machine, from /proc/net/tcp: a
/// connection shows there once per end, and the listener's end has the port as its local one.
fn clients_of(port: u16) -> usize {
    let table = std::fs::read_to_string("/proc/net/tcp").expect("Linux's TCP table");
    table
        .lines()
        .skip(1)
        .filter(|line| {
            let fields: Vec<&str> = line.split_whitespace().collect();
            let local_port = fields
                .get(1)
                .and_then(|a| a.rsplit(':').next())
                .and_then(|p| u16::from_str_radix(p, 16).ok());
            local_port == Some(port) && fields.get(3) == Some(&"01")
        })
        .count()
}

/// A tag at the survey's (2, 0): -60 dBm at both readers, above the emulator's -72 dBm limit.
const LLRP_TAG: &str = "E2000017010B016210000099";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_llrp_session_runs_on_the_sites_owner_and_follows_its_lease() {
    let _alone = ONE_CLUSTER_AT_A_TIME.lock().await;
    llrp_emulator::require_llrpkit();
    let TwoInstances {
        a,
        b,
        client,
        site,
        owner,
        _nats,
        _schema,
        _dir,
        ..
    } = two_instances().await;
    let cart = post(
        &client,
        a.url(&format!("/api/v1/sites/{site}/objects")),
        json!({"name": "cart", "tags": [LLRP_TAG.to_ascii_lowercase()], "width_m": 0.4, "height_m": 1.0}),
    )
    .await["id"]
        .as_i64()
        .unwrap();
    let (mut owner, survivor) = if owner == a.pid { (a, b) } else { (b, a) };

    // The device is added through the instance that does not run the site: the owner hears of
    // it and connects, since a reader takes one client.
    let port = free_port();
    let _emulator =
        llrp_emulator::Emulator::start(port, &[(LLRP_TAG, 1, -60.0), (LLRP_TAG, 2, -60.0)]);
    let device = post(
        &client,
        survivor.url(&format!("/api/v1/sites/{site}/devices")),
        json!({"name": "speedway", "kind": "llrp", "host": "127.0.0.1", "port": port,
               "antennas": {"1": "r1", "2": "r2"}}),
    )
    .await["id"]
        .as_i64()
        .unwrap();
    let device_path = format!("/api/v1/devices/{device}");
    poll(
        &client,
        owner.url(&device_path),
        Duration::from_secs(10),
        "the owner connects to the reader",
        connected,
    )
    .await;
    assert_eq!(
        clients_of(port),
        1,
        "only the site's owner holds the reader's session"
    );
    // The owner shares its status every half second.
    poll(
        &client,
        survivor.url(&device_path),
        Duration::from_secs(3),
        "the other instance answers with the owner's status",
        connected,
    )
    .await;
    let location = poll(
        &client,
        owner.url(&format!("/api/v1/objects/{cart}/location")),
        Duration::from_secs(5),
        "the reader's reads locate the cart",
        |status, _| status == StatusCode::OK,
    )
    .await;
    assert!(
        (location["x"].as_f64().unwrap() - 2.0).abs() < 1.0,
        "near (2, 0): {location}"
    );

    // kill -9 the owner: the survivor takes the site over and the session with it.
    owner.process.0.kill().expect("kill -9 the owner");
    owner.process.0.wait().unwrap();
    poll(
        &client,
        survivor.url(&device_path),
        Duration::from_secs(10),
        "the survivor takes the reader's session over",
        |status, device| connected(status, device) && clients_of(port) == 1,
    )
    .await;
}
