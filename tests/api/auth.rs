//! Tokens, roles, Origin and Host, rate limits and stream caps (#13), over a real port.

use reqwest::StatusCode;
use serde_json::{Value, json};
use tagsight::app::{self, Settings, StartError};
use tagsight::auth::Role;
use tagsight::limits::{RateLimit, StreamCaps};
use tagsight::service::tokens;
use tokio_tungstenite::tungstenite;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

use crate::helpers::{TestApp, assert_problem, spawn_app, spawn_app_with};

async fn token(app: &TestApp, role: Role, name: &str, site: Option<i64>) -> String {
    tokens::create(&app.state().store, role, name, site)
        .await
        .expect("a token")
        .1
}

fn reading(at: &str) -> Value {
    json!({"readings": [{"epc": "E1", "reader": "r1", "rssi_dbm": -60.0, "timestamp": at}]})
}

/// The HTTP status a WebSocket handshake got (101 when it opened).
async fn ws_status(app: &TestApp, path: &str, headers: &[(&str, &str)]) -> u16 {
    let mut request = app.ws_url(path).into_client_request().unwrap();
    for (name, value) in headers {
        let name = tungstenite::http::HeaderName::from_bytes(name.as_bytes()).unwrap();
        request.headers_mut().insert(name, value.parse().unwrap());
    }
    match tokio_tungstenite::connect_async(request).await {
        Ok((_, response)) => response.status().as_u16(),
        Err(tungstenite::Error::Http(response)) => response.status().as_u16(),
        Err(other) => panic!("handshake failed: {other}"),
    }
}

#[tokio::test]
async fn anonymous_requests_get_401_once_a_token_exists() {
    let app = spawn_app().await;
    let site = app.surveyed_site("home").await;
    // No token yet: a loopback server is open.
    assert_eq!(app.get("/api/v1/sites").await.status(), StatusCode::OK);

    let admin = token(&app, Role::Admin, "me", None).await;
    let response = app.get("/api/v1/sites").await;
    assert_eq!(response.headers()["www-authenticate"], "Bearer");
    assert_problem(response, StatusCode::UNAUTHORIZED).await;
    let response = app.delete(&format!("/api/v1/sites/{site}")).await;
    assert_problem(response, StatusCode::UNAUTHORIZED).await;
    let response = app
        .post(
            &format!("/api/v1/sites/{site}/readings"),
            &reading("2026-01-01T00:00:00Z"),
        )
        .await;
    assert_problem(response, StatusCode::UNAUTHORIZED).await;
    let webhook = format!("/api/v1/sites/{site}/readings/impinj");
    let response = app.post_raw(&webhook, "application/json", "[]").await;
    assert_problem(response, StatusCode::UNAUTHORIZED).await;
    let stream = format!("/api/v1/sites/{site}/stream");
    assert_eq!(ws_status(&app, &stream, &[]).await, 401);
    let response = app.get("/api/v1/no/such/route").await;
    assert_problem(response, StatusCode::UNAUTHORIZED).await;

    // What stays open: liveness and the page files.
    assert_eq!(app.get("/healthz").await.status(), StatusCode::OK);
    assert_eq!(app.get("/").await.status(), StatusCode::OK);
    assert_eq!(app.get("/js/api.js").await.status(), StatusCode::OK);

    // The token in each way it may be sent.
    let sites = app
        .client
        .get(app.url("/api/v1/sites"))
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap();
    assert_eq!(sites.status(), StatusCode::OK);
    let response = app
        .post_raw(
            &format!("{webhook}?access_token={admin}"),
            "application/json",
            "[]",
        )
        .await;
    assert_eq!(response.status(), StatusCode::ACCEPTED);
    let with_query = format!("{stream}?access_token={admin}");
    assert_eq!(ws_status(&app, &with_query, &[]).await, 101);
    // Only where a header cannot be set: elsewhere a query token is no token.
    let response = app
        .get(&format!("/api/v1/sites?access_token={admin}"))
        .await;
    assert_problem(response, StatusCode::UNAUTHORIZED).await;

    let response = app
        .client
        .get(app.url("/api/v1/sites"))
        .bearer_auth("tsk_0000")
        .send()
        .await
        .unwrap();
    assert_eq!(
        response.headers()["www-authenticate"],
        r#"Bearer error="invalid_token""#
    );
    assert_problem(response, StatusCode::UNAUTHORIZED).await;
}

#[tokio::test]
async fn roles_are_held_to_the_route_table() {
    let app = spawn_app().await;
    let home = app.surveyed_site("home").await;
    let other = app.surveyed_site("other").await;
    app.create_object(home, "keys", &["E1"]).await;
    let viewer = token(&app, Role::Viewer, "wall tablet", None).await;
    let device = token(&app, Role::Device, "reader", Some(home)).await;
    let metrics = token(&app, Role::Metrics, "prometheus", None).await;
    let installer = token(&app, Role::Installer, "fitter", None).await;
    let send = |method: reqwest::Method, path: &str, token: &str, body: Option<Value>| {
        let mut request = app.client.request(method, app.url(path)).bearer_auth(token);
        if let Some(body) = body {
            request = request.json(&body);
        }
        request.send()
    };
    use reqwest::Method;

    // A viewer reads but may not write.
    let list = send(Method::GET, "/api/v1/sites", &viewer, None)
        .await
        .unwrap();
    assert_eq!(list.status(), StatusCode::OK);
    let create = send(
        Method::POST,
        "/api/v1/sites",
        &viewer,
        Some(json!({"name": "x", "width_m": 2.0, "length_m": 2.0})),
    )
    .await
    .unwrap();
    assert_problem(create, StatusCode::FORBIDDEN).await;
    let delete = send(
        Method::DELETE,
        &format!("/api/v1/sites/{home}"),
        &viewer,
        None,
    )
    .await
    .unwrap();
    assert_problem(delete, StatusCode::FORBIDDEN).await;

    // A device feeds its own site only, and reads nothing.
    let own = send(
        Method::POST,
        &format!("/api/v1/sites/{home}/readings"),
        &device,
        Some(reading("2026-01-01T00:00:00Z")),
    )
    .await
    .unwrap();
    assert_eq!(own.status(), StatusCode::ACCEPTED);
    let foreign = send(
        Method::POST,
        &format!("/api/v1/sites/{other}/readings"),
        &device,
        Some(reading("2026-01-01T00:00:00Z")),
    )
    .await
    .unwrap();
    let detail = assert_problem(foreign, StatusCode::FORBIDDEN).await;
    assert!(detail.contains("own site"), "{detail}");
    let read = send(Method::GET, "/api/v1/sites", &device, None)
        .await
        .unwrap();
    assert_problem(read, StatusCode::FORBIDDEN).await;

    // /metrics: admin or metrics; a metrics token reads nothing else.
    let scrape = send(Method::GET, "/metrics", &metrics, None).await.unwrap();
    assert_eq!(scrape.status(), StatusCode::OK);
    assert_problem(
        send(Method::GET, "/api/v1/sites", &metrics, None)
            .await
            .unwrap(),
        StatusCode::FORBIDDEN,
    )
    .await;
    assert_problem(
        send(Method::GET, "/metrics", &viewer, None).await.unwrap(),
        StatusCode::FORBIDDEN,
    )
    .await;
    assert_problem(app.get("/metrics").await, StatusCode::UNAUTHORIZED).await;

    // Devices: installers create them, viewers do not.
    let body = json!({"name": "r700", "kind": "impinj-iot", "antennas": {"1": "r1"}});
    let path = format!("/api/v1/sites/{home}/devices");
    assert_problem(
        send(Method::POST, &path, &viewer, Some(body.clone()))
            .await
            .unwrap(),
        StatusCode::FORBIDDEN,
    )
    .await;
    let created = send(Method::POST, &path, &installer, Some(body))
        .await
        .unwrap();
    assert_eq!(created.status(), StatusCode::CREATED);

    // A revoked token stops working at once.
    tokens::revoke(&app.state().store, "wall tablet")
        .await
        .unwrap();
    let after = send(Method::GET, "/api/v1/sites", &viewer, None)
        .await
        .unwrap();
    assert_problem(after, StatusCode::UNAUTHORIZED).await;
}

#[tokio::test]
async fn foreign_origins_and_hosts_are_refused() {
    let app = spawn_app().await;
    let site = app.surveyed_site("home").await;
    let stream = format!("/api/v1/sites/{site}/stream");
    assert_eq!(
        ws_status(&app, &stream, &[("origin", "http://evil.example")]).await,
        403
    );
    let own_origin = app.base.clone();
    assert_eq!(
        ws_status(&app, &stream, &[("origin", &own_origin)]).await,
        101
    );

    // The cross-site form post of #13: text/plain to the webhook from another page.
    let response = app
        .client
        .post(app.url(&format!("/api/v1/sites/{site}/readings/impinj")))
        .header("origin", "http://evil.example")
        .header("content-type", "text/plain")
        .body("[]")
        .send()
        .await
        .unwrap();
    assert_problem(response, StatusCode::FORBIDDEN).await;
    // Reads from another origin are the browser's business (no CORS header, no access).
    let response = app
        .client
        .get(app.url("/api/v1/sites"))
        .header("origin", "http://evil.example")
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::OK);
    assert!(
        response
            .headers()
            .get("access-control-allow-origin")
            .is_none()
    );

    // DNS rebinding: a name that is not this server's.
    let response = app
        .client
        .get(app.url("/api/v1/sites"))
        .header("host", "attacker.example:8080")
        .send()
        .await
        .unwrap();
    let detail = assert_problem(response, StatusCode::FORBIDDEN).await;
    assert!(detail.contains("--allowed-host"), "{detail}");
    let response = app
        .client
        .get(app.url("/api/v1/sites"))
        .header("host", "localhost:1234")
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::OK);
}

#[tokio::test]
async fn configured_hosts_and_cors_origins_are_allowed() {
    let app = spawn_app_with(Settings {
        allowed_hosts: vec!["tagsight.lan".into()],
        cors_origins: vec!["https://dash.example".into()],
        ..Settings::default()
    })
    .await;
    let response = app
        .client
        .get(app.url("/api/v1/sites"))
        .header("host", "TAGSIGHT.lan:8080")
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::OK);
    let preflight = app
        .client
        .request(reqwest::Method::OPTIONS, app.url("/api/v1/sites"))
        .header("origin", "https://dash.example")
        .header("access-control-request-method", "POST")
        .header(
            "access-control-request-headers",
            "authorization, content-type",
        )
        .send()
        .await
        .unwrap();
    assert!(preflight.status().is_success(), "{}", preflight.status());
    assert_eq!(
        preflight.headers()["access-control-allow-origin"],
        "https://dash.example"
    );
    let response = app
        .client
        .post(app.url("/api/v1/sites"))
        .header("origin", "https://dash.example")
        .json(&json!({"name": "x", "width_m": 2.0, "length_m": 2.0}))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::CREATED);
}

#[tokio::test]
async fn a_non_loopback_bind_without_tokens_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let db = tagsight::store::Database::from(dir.path().join("tagsight.db"));
    let listener = tokio::net::TcpListener::bind("0.0.0.0:0").await.unwrap();
    match app::spawn(listener, &db).await {
        Err(StartError::NoTokens { .. }) => {}
        Err(other) => panic!("refused for the wrong reason: {other}"),
        Ok(_) => panic!("an open server on every interface"),
    }
    let message = StartError::NoTokens {
        addr: "0.0.0.0:8080".parse().unwrap(),
    }
    .to_string();
    assert!(message.contains("tagsight token create"), "{message}");

    let store = tagsight::store::Store::open(&db).await.unwrap();
    tokens::create(&store, Role::Admin, "me", None)
        .await
        .unwrap();
    store.close().await;
    let listener = tokio::net::TcpListener::bind("0.0.0.0:0").await.unwrap();
    let server = app::spawn(listener, &db)
        .await
        .expect("starts with a token");
    server.stop().await.unwrap();
}

#[tokio::test]
async fn the_token_cli_creates_lists_and_revokes() {
    let app = spawn_app().await;
    let site = app.create_site("home").await;
    let db = app.database().to_cli_arg();
    let cli = |args: &[&str]| {
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_tagsight"))
            .args(args)
            .arg("--database")
            .arg(&db)
            .output()
            .expect("the binary runs");
        (
            output.status.success(),
            String::from_utf8(output.stdout).unwrap(),
            String::from_utf8(output.stderr).unwrap(),
        )
    };
    let (ok, out, err) = cli(&["token", "create", "--role", "viewer", "--name", "tablet"]);
    assert!(ok, "{err}");
    let token = out
        .lines()
        .last()
        .expect("the token is the last line")
        .to_owned();
    assert!(token.starts_with("tsk_"), "{out}");
    let site_arg = site.to_string();
    let (ok, out, _) = cli(&[
        "token", "create", "--role", "device", "--name", "r700", "--site", &site_arg,
    ]);
    assert!(
        ok && out.lines().last().unwrap().starts_with("tsk_"),
        "{out}"
    );
    let (ok, _, err) = cli(&["token", "create", "--role", "device", "--name", "nosite"]);
    assert!(!ok && err.contains("--site"), "{err}");
    let (ok, _, err) = cli(&["token", "create", "--role", "root", "--name", "x"]);
    assert!(!ok && err.contains("viewer"), "{err}");

    let response = app
        .client
        .get(app.url("/api/v1/sites"))
        .bearer_auth(&token)
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::OK);

    let (ok, out, _) = cli(&["token", "list"]);
    assert!(
        ok && out.contains("tablet") && out.contains("r700"),
        "{out}"
    );
    assert!(!out.contains(&token), "list never shows a token");

    let (ok, _, err) = cli(&["token", "revoke", "--name", "tablet"]);
    assert!(ok, "{err}");
    let response = app
        .client
        .get(app.url("/api/v1/sites"))
        .bearer_auth(&token)
        .send()
        .await
        .unwrap();
    assert_problem(response, StatusCode::UNAUTHORIZED).await;
    let (ok, _, err) = cli(&["token", "revoke", "--name", "tablet"]);
    assert!(!ok && err.contains("tablet"), "{err}");
}

#[tokio::test]
async fn rate_limits_answer_429_with_retry_after() {
    let slow = RateLimit {
        per_second: 0.5,
        burst: 3.0,
    };
    let app = spawn_app_with(Settings {
        rate_per_address: slow,
        ..Settings::default()
    })
    .await;
    for _ in 0..3 {
        assert_eq!(app.get("/api/v1/sites").await.status(), StatusCode::OK);
    }
    let response = app.get("/api/v1/sites").await;
    assert_eq!(response.headers()["retry-after"], "2");
    assert_problem(response, StatusCode::TOO_MANY_REQUESTS).await;

    let app = spawn_app_with(Settings {
        rate_per_token: slow,
        ..Settings::default()
    })
    .await;
    let first = token(&app, Role::Viewer, "a", None).await;
    let second = token(&app, Role::Viewer, "b", None).await;
    let get = |token: &str| {
        app.client
            .get(app.url("/api/v1/sites"))
            .bearer_auth(token)
            .send()
    };
    for _ in 0..3 {
        assert_eq!(get(&first).await.unwrap().status(), StatusCode::OK);
    }
    assert_problem(get(&first).await.unwrap(), StatusCode::TOO_MANY_REQUESTS).await;
    assert_eq!(
        get(&second).await.unwrap().status(),
        StatusCode::OK,
        "per token"
    );
}

#[tokio::test]
async fn websocket_clients_are_capped() {
    let app = spawn_app_with(Settings {
        streams: StreamCaps {
            global: 10,
            per_address: 2,
        },
        ..Settings::default()
    })
    .await;
    let site = app.create_site("home").await;
    let url = app.ws_url(&format!("/api/v1/sites/{site}/stream"));
    let first = tokio_tungstenite::connect_async(&url).await.unwrap();
    let _second = tokio_tungstenite::connect_async(&url).await.unwrap();
    let path = format!("/api/v1/sites/{site}/stream");
    assert_eq!(ws_status(&app, &path, &[]).await, 429);
    drop(first);
    // The closed stream's slot comes back once its task sees the close.
    let mut reopened = 0;
    for _ in 0..50 {
        reopened = ws_status(&app, &path, &[]).await;
        if reopened == 101 {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    assert_eq!(reopened, 101);
}

#[tokio::test]
async fn llrp_hosts_outside_the_device_networks_are_refused() {
    let app = spawn_app().await;
    let site = app.surveyed_site("home").await;
    let path = format!("/api/v1/sites/{site}/devices");
    let body =
        |host: &str| json!({"name": host, "kind": "llrp", "host": host, "antennas": {"1": "r1"}});
    let detail = assert_problem(
        app.post(&path, &body("8.8.8.8")).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("device networks"), "{detail}");
    assert_problem(
        app.post(&path, &body("169.254.169.254")).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    // A closed port on loopback: the status says the reader is unreachable, not why.
    let closed = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = closed.local_addr().unwrap().port();
    drop(closed);
    let mut device = body("127.0.0.1");
    device["port"] = json!(port);
    let id = app.post_ok(&path, &device, StatusCode::CREATED).await["id"]
        .as_i64()
        .unwrap();
    let mut status = Value::Null;
    for _ in 0..100 {
        status = app.get_ok(&format!("/api/v1/devices/{id}")).await;
        if status["last_error"].is_string() {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    let error = status["last_error"].as_str().expect("an error");
    assert_eq!(error, tagsight::tracking::llrp::DEVICE_ERROR);
    assert!(!error.to_lowercase().contains("refused"), "{error}");
}

#[tokio::test]
async fn the_number_of_devices_is_capped() {
    let app = spawn_app().await;
    let site = app.surveyed_site("home").await;
    let path = format!("/api/v1/sites/{site}/devices");
    let body = |i: usize| json!({"name": format!("r700-{i}"), "kind": "impinj-iot", "antennas": {"1": "r1"}});
    for i in 0..tagsight::service::devices::MAX_DEVICES {
        app.post_ok(&path, &body(i), StatusCode::CREATED).await;
    }
    let detail = assert_problem(
        app.post(&path, &body(usize::MAX)).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("delete one"), "{detail}");
}
