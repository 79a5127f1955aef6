use reqwest::StatusCode;
use serde_json::json;

use crate::helpers::{assert_problem, spawn_app};

#[tokio::test]
async fn readers_are_created_listed_and_deleted() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    let r1 = app.create_reader(site, "antenna-1", 0.0, 1.2).await;
    app.create_reader(site, "antenna-2", 4.0, 1.2).await;
    let list = app.get_ok(&format!("/api/v1/sites/{site}/readers")).await;
    let names: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["antenna-1", "antenna-2"]);
    assert_eq!(
        app.delete(&format!("/api/v1/sites/{site}/readers/{r1}"))
            .await
            .status(),
        StatusCode::NO_CONTENT
    );
    assert_eq!(
        app.get_ok(&format!("/api/v1/sites/{site}/readers"))
            .await
            .as_array()
            .unwrap()
            .len(),
        1
    );
    assert_problem(
        app.delete(&format!("/api/v1/sites/{site}/readers/{r1}"))
            .await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

#[tokio::test]
async fn reader_names_are_unique_per_site() {
    let app = spawn_app().await;
    let a = app.create_site("a").await;
    let b = app.create_site("b").await;
    app.create_reader(a, "r1", 0.0, 0.0).await;
    app.create_reader(b, "r1", 0.0, 0.0).await;
    let response = app
        .post(
            &format!("/api/v1/sites/{a}/readers"),
            &json!({"name": "r1", "x": 1, "y": 1, "z": 1}),
        )
        .await;
    assert_problem(response, StatusCode::CONFLICT).await;
}

#[tokio::test]
async fn reader_errors() {
    let app = spawn_app().await;
    let response = app
        .post(
            "/api/v1/sites/7/readers",
            &json!({"name": "r1", "x": 0, "y": 0, "z": 0}),
        )
        .await;
    assert_problem(response, StatusCode::NOT_FOUND).await;
    let site = app.create_site("lab").await;
    let response = app
        .post(
            &format!("/api/v1/sites/{site}/readers"),
            &json!({"name": "", "x": 0, "y": 0, "z": 0}),
        )
        .await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    let response = app
        .post(
            &format!("/api/v1/sites/{site}/readers"),
            &json!({"name": "r", "x": "left", "y": 0, "z": 0}),
        )
        .await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
}
