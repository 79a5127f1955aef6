//! `spawn_app()`: tagsight on 127.0.0.1:0 over a fresh database, with a typed client.
//!
//! The database is a SQLite file in a temporary directory, or, when
//! `TAGSIGHT_TEST_POSTGRES_URL` names a PostgreSQL server, a schema of its own on that server,
//! dropped when the test ends.

use reqwest::{Response, StatusCode};
use serde_json::{Value, json};
use tagsight::app::{self, Server};
use tagsight::store::{Database, ScratchSchema};
use tempfile::TempDir;

/// The PostgreSQL server the tests may use, e.g. `postgres://postgres@127.0.0.1:5432/test`.
pub const POSTGRES_URL_VARIABLE: &str = "TAGSIGHT_TEST_POSTGRES_URL";

pub struct TestApp {
    pub base: String,
    pub client: reqwest::Client,
    server: Option<Server>,
    settings: app::Settings,
    database: Database,
    _dir: TempDir,
    /// Dropped after the server: the schema goes once nothing uses it.
    _schema: Option<ScratchSchema>,
}

/// Which backend a test's server runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// PostgreSQL when the variable names a server, else SQLite.
    Chosen,
    /// SQLite always, for what only a SQLite file offers (`tagsight backup`).
    Sqlite,
}

pub async fn spawn_app() -> TestApp {
    spawn_app_with(app::Settings::default()).await
}

pub async fn spawn_app_with(settings: app::Settings) -> TestApp {
    spawn_app_on(Backend::Chosen, settings).await
}

pub async fn spawn_app_on(backend: Backend, settings: app::Settings) -> TestApp {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let postgres = std::env::var(POSTGRES_URL_VARIABLE)
        .ok()
        .filter(|url| !url.is_empty() && backend == Backend::Chosen);
    let (database, schema) = match postgres {
        Some(server) => {
            let schema = ScratchSchema::create(&server)
                .await
                .expect("a scratch schema on the test PostgreSQL server");
            (schema.database(), Some(schema))
        }
        None => (Database::from(dir.path().join("tagsight.db")), None),
    };
    let server = start(&database, settings.clone()).await;
    TestApp {
        base: format!("http://{}", server.addr),
        client: reqwest::Client::new(),
        server: Some(server),
        settings,
        database,
        _dir: dir,
        _schema: schema,
    }
}

async fn start(database: &Database, settings: app::Settings) -> Server {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("a free port");
    app::spawn_with(listener, database, settings)
        .await
        .expect("the server starts")
}

/// Asserts the status and that the body is problem+json naming the status; returns the detail.
pub async fn assert_problem(response: Response, status: StatusCode) -> String {
    assert_eq!(response.status(), status, "unexpected status");
    let content_type = response.headers()["content-type"]
        .to_str()
        .unwrap()
        .to_owned();
    assert_eq!(content_type, "application/problem+json");
    let body: Value = response.json().await.unwrap();
    assert_eq!(body["status"], status.as_u16());
    assert!(
        body["title"].is_string() && body["type"].is_string(),
        "{body}"
    );
    body["detail"].as_str().expect("a detail").to_owned()
}

impl TestApp {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub fn ws_url(&self, path: &str) -> String {
        format!("{}{path}", self.base.replacen("http://", "ws://", 1))
    }

    /// The database the server runs on.
    pub fn database(&self) -> &Database {
        &self.database
    }

    pub fn state(&self) -> &app::AppState {
        &self.server.as_ref().expect("running").state
    }

    /// Stops the server and starts a new one on the same database (a new port).
    pub async fn restart(&mut self) {
        self.server
            .take()
            .expect("running")
            .stop()
            .await
            .expect("a clean stop");
        let server = start(&self.database, self.settings.clone()).await;
        self.base = format!("http://{}", server.addr);
        self.server = Some(server);
    }

    pub async fn stop(mut self) {
        self.server
            .take()
            .expect("running")
            .stop()
            .await
            .expect("a clean stop");
    }

    pub async fn get(&self, path: &str) -> Response {
        self.client.get(self.url(path)).send().await.unwrap()
    }

    pub async fn delete(&self, path: &str) -> Response {
        self.client.delete(self.url(path)).send().await.unwrap()
    }

    pub async fn post(&self, path: &str, body: &Value) -> Response {
        self.client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .unwrap()
    }

    pub async fn post_raw(
        &self,
        path: &str,
        content_type: &str,
        body: impl Into<reqwest::Body>,
    ) -> Response {
        self.client
            .post(self.url(path))
            .header("content-type", content_type)
            .body(body)
            .send()
            .await
            .unwrap()
    }

    pub async fn put(&self, path: &str, body: &Value) -> Response {
        self.client
            .put(self.url(path))
            .json(body)
            .send()
            .await
            .unwrap()
    }

    pub async fn patch(&self, path: &str, body: &Value) -> Response {
        self.client
            .patch(self.url(path))
            .json(body)
            .send()
            .await
            .unwrap()
    }

    /// PUTs and asserts 200, returning the JSON body.
    pub async fn put_ok(&self, path: &str, body: &Value) -> Value {
        let response = self.put(path, body).await;
        let got = response.status();
        let text = response.text().await.unwrap();
        assert_eq!(got, StatusCode::OK, "PUT {path}: {text}");
        serde_json::from_str(&text).unwrap()
    }

    /// POSTs and asserts the status, returning the JSON body.
    pub async fn post_ok(&self, path: &str, body: &Value, status: StatusCode) -> Value {
        let response = self.post(path, body).await;
        let got = response.status();
        let text = response.text().await.unwrap();
        assert_eq!(got, status, "POST {path}: {text}");
        serde_json::from_str(&text).unwrap()
    }

    pub async fn get_ok(&self, path: &str) -> Value {
        let response = self.get(path).await;
        let got = response.status();
        let text = response.text().await.unwrap();
        assert_eq!(got, StatusCode::OK, "GET {path}: {text}");
        serde_json::from_str(&text).unwrap()
    }

    /// A 4 m x 3 m site; returns its id.
    pub async fn create_site(&self, name: &str) -> i64 {
        self.create_site_with(json!({"name": name, "width_m": 4.0, "length_m": 3.0}))
            .await
    }

    pub async fn create_site_with(&self, body: Value) -> i64 {
        self.post_ok("/api/v1/sites", &body, StatusCode::CREATED)
            .await["id"]
            .as_i64()
            .unwrap()
    }

    pub async fn create_reader(&self, site: i64, name: &str, x: f64, y: f64) -> i64 {
        let body = json!({"name": name, "x": x, "y": y, "z": 1.0});
        self.post_ok(
            &format!("/api/v1/sites/{site}/readers"),
            &body,
            StatusCode::CREATED,
        )
        .await["id"]
            .as_i64()
            .unwrap()
    }

    pub async fn add_fingerprint(&self, site: i64, x: f64, y: f64, rssi: Value) -> i64 {
        let body = json!({"x": x, "y": y, "rssi": rssi});
        self.post_ok(
            &format!("/api/v1/sites/{site}/fingerprints"),
            &body,
            StatusCode::CREATED,
        )
        .await["id"]
            .as_i64()
            .unwrap()
    }

    pub async fn create_object(&self, site: i64, name: &str, tags: &[&str]) -> i64 {
        let body = json!({"name": name, "tags": tags, "width_m": 0.4, "height_m": 1.0});
        self.post_ok(
            &format!("/api/v1/sites/{site}/objects"),
            &body,
            StatusCode::CREATED,
        )
        .await["id"]
            .as_i64()
            .unwrap()
    }

    pub async fn post_readings(&self, site: i64, readings: Value) -> Response {
        self.post(
            &format!("/api/v1/sites/{site}/readings"),
            &json!({"readings": readings}),
        )
        .await
    }

    /// A site with readers r1 (0,0) and r2 (4,0) and four fingerprints on a 2 m grid whose RSSI
    /// falls 10 dB per metre from each reader, so every corner is distinct.
    pub async fn surveyed_site(&self, name: &str) -> i64 {
        let site = self.create_site(name).await;
        self.create_reader(site, "r1", 0.0, 0.0).await;
        self.create_reader(site, "r2", 4.0, 0.0).await;
        for (x, y, r1, r2) in [
            (0.0, 0.0, -40.0, -80.0),
            (2.0, 0.0, -60.0, -60.0),
            (0.0, 2.0, -60.0, -85.0),
            (2.0, 2.0, -70.0, -70.0),
        ] {
            self.add_fingerprint(site, x, y, json!({"r1": r1, "r2": r2}))
                .await;
        }
        site
    }
}
