//! `tagsight backup`: a consistent copy of a SQLite database a server is writing.

use std::process::Command;

use reqwest::StatusCode;
use serde_json::json;
use tagsight::app::Settings;
use tagsight::store::Database;

use crate::helpers::{Backend, spawn_app_on};

#[tokio::test]
async fn backup_copies_a_live_database() {
    let app = spawn_app_on(Backend::Sqlite, Settings::default()).await;
    let site = app.surveyed_site("hall").await;
    app.create_object(site, "guitar", &["E1"]).await;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("copy.db");

    // Writes go on while the copy is taken.
    let writer = {
        let client = app.client.clone();
        let url = app.url(&format!("/api/v1/sites/{site}/fingerprints"));
        tokio::spawn(async move {
            for i in 0..40 {
                let body = json!({"x": 0.05 * f64::from(i), "y": 1.0, "rssi": {"r1": -50.0}});
                let response = client.post(&url).json(&body).send().await.unwrap();
                assert_eq!(response.status(), StatusCode::CREATED);
            }
        })
    };
    let binary = env!("CARGO_BIN_EXE_tagsight");
    let database = app.database().to_cli_arg();
    let copy = out.clone();
    let status = tokio::task::spawn_blocking(move || {
        Command::new(binary)
            .args(["backup", "--database"])
            .arg(&database)
            .arg("--out")
            .arg(&copy)
            .status()
            .unwrap()
    })
    .await
    .unwrap();
    writer.await.unwrap();
    assert!(status.success());

    let copy = tagsight::store::Store::open(&Database::from(out.clone()))
        .await
        .unwrap();
    let sites = copy.list_sites().await.unwrap();
    assert_eq!(sites.len(), 1);
    assert_eq!(sites[0].name, "hall");
    let fingerprints = copy.list_fingerprints(site, None).await.unwrap();
    assert!(
        (4..=44).contains(&fingerprints.len()),
        "{} fingerprints",
        fingerprints.len()
    );
    assert_eq!(copy.list_objects(site, None).await.unwrap().len(), 1);
    copy.close().await;

    // The copy is never written over.
    let again = Command::new(binary)
        .args(["backup", "--database"])
        .arg(app.database().to_cli_arg())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!again.status.success());
}

/// PostgreSQL is backed up with its own tool; the command says so instead of trying.
#[test]
fn backup_of_a_postgres_database_names_pg_dump() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_tagsight"))
        .args([
            "backup",
            "--database",
            "postgres://nobody@127.0.0.1:1/none",
            "--out",
        ])
        .arg(dir.path().join("copy.db"))
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert!(stderr.contains("pg_dump"), "{stderr}");
    assert!(!dir.path().join("copy.db").exists());
}
