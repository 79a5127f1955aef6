use reqwest::StatusCode;
use serde_json::json;

use crate::helpers::{assert_problem, spawn_app};

#[tokio::test]
async fn healthz_answers_ok() {
    let app = spawn_app().await;
    assert_eq!(app.get_ok("/healthz").await, json!({"status": "ok"}));
    let status = tagsight::healthcheck::check(&app.base).await;
    assert!(status.is_ok());
}

#[tokio::test]
async fn healthcheck_fails_when_nothing_listens() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    drop(listener);
    assert!(
        tagsight::healthcheck::check(&format!("http://{addr}"))
            .await
            .is_err()
    );
}

#[tokio::test]
async fn metrics_count_readings() {
    let app = spawn_app().await;
    let site = app.surveyed_site("hall").await;
    app.create_object(site, "guitar", &["E1"]).await;
    let response = app
        .post_readings(
            site,
            json!([{"epc": "E1", "reader": "r1", "rssi_dbm": -50.0}]),
        )
        .await;
    assert_eq!(response.status(), StatusCode::ACCEPTED);
    let text = app.get("/metrics").await.text().await.unwrap();
    assert!(
        text.contains("tagsight_readings_total{source=\"json\"} 1"),
        "{text}"
    );
}

#[tokio::test]
async fn metrics_label_requests_by_route_template_and_count_refusals() {
    let app = spawn_app().await;
    let site = app.create_site("hall").await;
    app.get_ok(&format!("/api/v1/sites/{site}")).await;
    assert_problem(app.get("/api/v1/sites/4242").await, StatusCode::NOT_FOUND).await;
    let text = app.get("/metrics").await.text().await.unwrap();
    let ok =
        r#"tagsight_http_requests_total{method="GET",route="/api/v1/sites/{site}",status="200"} 1"#;
    let missing =
        r#"tagsight_http_requests_total{method="GET",route="/api/v1/sites/{site}",status="404"} 1"#;
    assert!(text.contains(ok), "{text}");
    assert!(text.contains(missing), "{text}");
    assert!(
        !text.contains("/api/v1/sites/4242"),
        "raw URIs are not labels"
    );
    assert!(text.contains(r#"tagsight_http_request_duration_seconds_count{method="POST",route="/api/v1/sites",status="201"} 1"#));
    assert!(text.contains(r#"tagsight_rejected_requests_total{cause="not_found"} 1"#));
    for gauge in ["tagsight_worker_queue_depth 0", "tagsight_stream_clients 0"] {
        assert!(text.contains(gauge), "{gauge} in {text}");
    }
}

#[tokio::test]
async fn unknown_api_path_is_not_a_500() {
    let app = spawn_app().await;
    let response = app.get("/api/v1/sites/not-a-number").await;
    assert_problem(response, StatusCode::BAD_REQUEST).await;
}

#[tokio::test]
async fn an_unknown_page_is_a_404_page_not_the_dashboard() {
    let app = spawn_app().await;
    for path in ["/docs", "/nonexistent.html", "/js/nothing.js"] {
        let response = app.get(path).await;
        assert_eq!(response.status(), StatusCode::NOT_FOUND, "{path}");
        let body = response.text().await.unwrap();
        assert!(body.contains("No such page"), "{path}: {body}");
    }
    let dashboard = app.get("/").await;
    assert_eq!(dashboard.status(), StatusCode::OK);
    assert!(!dashboard.text().await.unwrap().contains("No such page"));
}

#[tokio::test]
async fn an_address_in_use_is_named_with_what_to_do() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap();
    let error = tagsight::app::bind(addr).await.unwrap_err();
    let message = error.to_string();
    assert!(message.contains(&addr.to_string()), "{message}");
    assert!(message.contains("--bind"), "{message}");
}

/// Logs written anywhere but a terminal (a file, a pipe, a journal) carry no colour codes.
#[tokio::test]
async fn logs_to_a_file_carry_no_colour_codes() {
    use std::io::{BufRead, BufReader, Read};
    use std::process::{Command, Stdio};

    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tagsight"))
        .args(["serve", "--bind", "127.0.0.1:0", "--database"])
        .arg(dir.path().join("t.db"))
        .env_remove("NO_COLOR")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    assert!(line.starts_with("tagsight listening on"), "{line}");
    let stopped = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(stopped.success());
    let mut log = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut log)
        .unwrap();
    child.wait().unwrap();
    assert!(log.contains("shutting down"), "{log}");
    assert!(!log.contains('\x1b'), "escape codes in {log:?}");
}
