use reqwest::StatusCode;
use serde_json::json;

use crate::helpers::{assert_problem, spawn_app};

#[tokio::test]
async fn objects_with_tags_and_windows() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    let body = json!({"name": "guitar", "tags": ["E1", "E2"], "width_m": 0.4, "height_m": 1.0});
    let created = app
        .post_ok(
            &format!("/api/v1/sites/{site}/objects"),
            &body,
            StatusCode::CREATED,
        )
        .await;
    assert_eq!(created["window"], json!({"width": 32, "height": 80}));
    assert_eq!(created["tags"], json!(["E1", "E2"]));
    assert_eq!(created["location"], json!(null));
    let id = created["id"].as_i64().unwrap();
    assert_eq!(
        app.get_ok(&format!("/api/v1/objects/{id}")).await["name"],
        "guitar"
    );
    assert_eq!(
        app.get_ok(&format!("/api/v1/sites/{site}/objects?name=chair"))
            .await,
        json!([])
    );
    assert_eq!(
        app.delete(&format!("/api/v1/objects/{id}")).await.status(),
        StatusCode::NO_CONTENT
    );
    assert_problem(
        app.get(&format!("/api/v1/objects/{id}")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

#[tokio::test]
async fn object_conflicts_and_validation() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    app.create_object(site, "guitar", &["E1"]).await;
    let path = format!("/api/v1/sites/{site}/objects");
    let same_name = json!({"name": "guitar", "tags": ["E9"], "width_m": 0.4, "height_m": 1.0});
    assert_problem(app.post(&path, &same_name).await, StatusCode::CONFLICT).await;
    let same_tag = json!({"name": "cello", "tags": ["E1"], "width_m": 0.4, "height_m": 1.0});
    let detail = assert_problem(app.post(&path, &same_tag).await, StatusCode::CONFLICT).await;
    assert!(detail.contains("EPC"), "{detail}");
    #[rustfmt::skip]
    let cases = [
        (json!({"name": "a", "tags": [], "width_m": 0.4, "height_m": 1.0}), "tags"),
        (json!({"name": "a", "tags": ["E5", "E5"], "width_m": 0.4, "height_m": 1.0}), "twice"),
        (json!({"name": "a", "tags": ["E5"], "width_m": 0, "height_m": 1.0}), "width_m"),
        (json!({"name": "a", "tags": ["E5"], "width_m": 0.4, "height_m": 1.0, "window": {"width": 30, "height": 80}}), "window.width"),
    ];
    for (body, expected) in cases {
        let detail = assert_problem(
            app.post(&path, &body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
        )
        .await;
        assert!(detail.contains(expected), "{body}: {detail}");
    }
}

#[tokio::test]
async fn location_with_directions_for_a_person() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let object = app.create_object(site, "guitar", &["E1"]).await;
    assert_problem(
        app.get(&format!("/api/v1/objects/{object}/location")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    let readings = json!([
        {"epc": "E1", "reader": "r1", "rssi_dbm": -70.0},
        {"epc": "E1", "reader": "r2", "rssi_dbm": -70.0},
    ]);
    app.post_readings(site, readings).await;
    // the object is at (2,2); a person at (0,2) facing +y has it at 3 o'clock, 2 m away
    let location = app
        .get_ok(&format!(
            "/api/v1/objects/{object}/location?from_x=0&from_y=2&heading_deg=0"
        ))
        .await;
    assert_eq!(location["clock"], 3);
    assert_eq!(location["distance_m"], 2.0);
    let phrase = location["phrase"].as_str().unwrap();
    assert!(
        phrase.starts_with("guitar: 2 metres at 3 o'clock, within about "),
        "{phrase}"
    );
    let plain = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert!(plain.get("clock").is_none());
    let phrase = plain["phrase"].as_str().unwrap();
    assert!(
        phrase.starts_with("guitar: within about ") && !phrase.contains("o'clock"),
        "{phrase}"
    );
    assert_eq!(plain["zone"], json!(null), "no floor plan, no zone");
    let response = app
        .get(&format!("/api/v1/objects/{object}/location?from_x=1"))
        .await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    // A position far off any site is refused with a readable number, not a 309-digit phrase.
    let response = app
        .get(&format!(
            "/api/v1/objects/{object}/location?from_x=1e308&from_y=0"
        ))
        .await;
    let detail = assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(
        detail.starts_with("from_x") && detail.contains("1e308") && detail.len() < 100,
        "{detail}"
    );
    let response = app
        .get(&format!(
            "/api/v1/objects/{object}/location?from_x=0&from_y=0&heading_deg=1e9"
        ))
        .await;
    let detail = assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(detail.starts_with("heading_deg"), "{detail}");
    assert_problem(
        app.get("/api/v1/objects/4242/location").await,
        StatusCode::NOT_FOUND,
    )
    .await;
}
