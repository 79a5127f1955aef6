//! `tagsight backup`: a consistent copy of a database a server is writing.

use std::process::Command;

use reqwest::StatusCode;
use serde_json::json;

use crate::helpers::spawn_app;

#[tokio::test]
async fn backup_copies_a_live_database() {
    let app = spawn_app().await;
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
    let database = app.db_path().to_owned();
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

    let copy = tagsight::store::Store::open(&out).await.unwrap();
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
        .arg(app.db_path())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!again.status.success());
}
