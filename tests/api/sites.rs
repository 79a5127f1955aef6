use reqwest::StatusCode;
use serde_json::json;

use crate::helpers::{assert_problem, spawn_app};

#[tokio::test]
async fn create_site_fills_defaults() {
    let app = spawn_app().await;
    let site = app
        .post_ok(
            "/api/v1/sites",
            &json!({"name": "lab", "width_m": 4.8, "length_m": 2.4}),
            StatusCode::CREATED,
        )
        .await;
    assert_eq!(site["name"], "lab");
    assert_eq!(site["default_rssi_dbm"], -90.0);
    assert_eq!(site["k"], 4);
    assert_eq!(site["weighting"], "idw");
    assert_eq!(site["window_ms"], 1000);
    assert_eq!(site["delta_m"], json!(null));
    // no survey yet: the paper's delta is in force
    assert_eq!(site["effective_delta_m"], 1.04);
    let listed = app.get_ok("/api/v1/sites").await;
    assert_eq!(listed.as_array().unwrap().len(), 1);
}

#[tokio::test]
async fn duplicate_site_name_conflicts() {
    let app = spawn_app().await;
    app.create_site("lab").await;
    let response = app
        .post(
            "/api/v1/sites",
            &json!({"name": "lab", "width_m": 1.0, "length_m": 1.0}),
        )
        .await;
    let detail = assert_problem(response, StatusCode::CONFLICT).await;
    assert!(detail.contains("already exists"), "{detail}");
}

#[tokio::test]
async fn malformed_and_invalid_bodies() {
    let app = spawn_app().await;
    let response = app
        .post_raw("/api/v1/sites", "application/json", "{\"name\": ")
        .await;
    assert_problem(response, StatusCode::BAD_REQUEST).await;
    let response = app.post("/api/v1/sites", &json!({"name": "x"})).await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    let response = app.post_raw("/api/v1/sites", "text/plain", "{}").await;
    assert_problem(response, StatusCode::UNSUPPORTED_MEDIA_TYPE).await;
    let response = app
        .post(
            "/api/v1/sites",
            &json!({"name": "x", "width_m": 4.0, "length_m": 3.0, "weighting": "closest"}),
        )
        .await;
    let detail = assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(detail.contains("weighting"), "{detail}");
    let response = app
        .post(
            "/api/v1/sites",
            &json!({"name": "x", "width_m": -4.0, "length_m": 3.0}),
        )
        .await;
    let detail = assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(detail.contains("width_m"), "{detail}");
    let response = app
        .post(
            "/api/v1/sites",
            &json!({"name": "x", "width_m": 4.0, "length_m": 3.0, "k": 0}),
        )
        .await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(app.get_ok("/api/v1/sites").await, json!([]));
}

#[tokio::test]
async fn unknown_site_is_404() {
    let app = spawn_app().await;
    assert_problem(app.get("/api/v1/sites/999").await, StatusCode::NOT_FOUND).await;
    assert_problem(app.delete("/api/v1/sites/999").await, StatusCode::NOT_FOUND).await;
    let response = app.patch("/api/v1/sites/999", &json!({"k": 3})).await;
    assert_problem(response, StatusCode::NOT_FOUND).await;
}

#[tokio::test]
async fn patch_changes_fields_and_clears_delta() {
    let app = spawn_app().await;
    let site = app
        .create_site_with(json!({"name": "lab", "width_m": 4.0, "length_m": 3.0, "delta_m": 0.8}))
        .await;
    let patched: serde_json::Value = app
        .patch(
            &format!("/api/v1/sites/{site}"),
            &json!({"k": 3, "weighting": "uniform"}),
        )
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(patched["k"], 3);
    assert_eq!(patched["weighting"], "uniform");
    assert_eq!(patched["delta_m"], 0.8, "absent fields stay");
    let cleared: serde_json::Value = app
        .patch(&format!("/api/v1/sites/{site}"), &json!({"delta_m": null}))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(cleared["delta_m"], json!(null));
    let response = app
        .patch(&format!("/api/v1/sites/{site}"), &json!({"window_ms": 0}))
        .await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
}

#[tokio::test]
async fn delete_site_cascades() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    assert_eq!(
        app.delete(&format!("/api/v1/sites/{site}")).await.status(),
        StatusCode::NO_CONTENT
    );
    assert_problem(
        app.get(&format!("/api/v1/sites/{site}/readers")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    assert_problem(
        app.get(&format!("/api/v1/objects/{object}")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    // the name is free again
    app.create_site("lab").await;
}

#[tokio::test]
async fn derived_delta_comes_from_the_survey() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let view = app.get_ok(&format!("/api/v1/sites/{site}")).await;
    let derived = view["derived_delta_m"]
        .as_f64()
        .expect("derived with four positions");
    // clamped to [grid cell 2 m, half the 5 m diagonal]
    assert!((2.0..=2.5).contains(&derived), "{derived}");
    assert_eq!(view["effective_delta_m"], derived);
}

#[tokio::test]
async fn ids_are_never_reused_after_a_delete() {
    let app = spawn_app().await;
    let first = app.create_site("first").await;
    let object = app.create_object(first, "guitar", &["E1"]).await;
    assert_eq!(
        app.delete(&format!("/api/v1/sites/{first}")).await.status(),
        StatusCode::NO_CONTENT
    );
    let second = app.create_site("second").await;
    let other = app.create_object(second, "keys", &["E2"]).await;
    assert!(second > first, "site id {second} reused");
    assert!(other > object, "object id {other} reused");
    // A cached id of the deleted object names nothing, not the new one.
    assert_problem(
        app.get(&format!("/api/v1/objects/{object}")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

/// serde_json's default parser read -120.00000000000001 as -120.0, so a value just below the
/// schema's minimum was accepted (schemathesis found it); numbers are now read exactly.
#[tokio::test]
async fn a_value_one_ulp_outside_a_bound_is_refused() {
    let app = spawn_app().await;
    let site = app.create_site("edge").await;
    let response = app
        .patch(
            &format!("/api/v1/sites/{site}"),
            &json!({"default_rssi_dbm": -120.00000000000001}),
        )
        .await;
    assert_eq!(response.status(), StatusCode::UNPROCESSABLE_ENTITY);
}
