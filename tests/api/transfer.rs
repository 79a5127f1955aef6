//! Export and import of a whole site, and the survey's listings imported back.

use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::cameras::kinect_camera;
use crate::helpers::{TestApp, assert_problem, spawn_app};

/// A 4.8 m x 2.4 m room with three readers and a 5 x 3 grid of fingerprints whose RSSI falls
/// with distance (with a per-point wobble, so that ties are rare), an object, a camera and a
/// disabled LLRP device.
async fn furnished_site(app: &TestApp, name: &str) -> i64 {
    let site = app
        .create_site_with(json!({"name": name, "width_m": 4.8, "length_m": 2.4, "k": 3}))
        .await;
    let readers = [("r1", 0.0, 0.0), ("r2", 4.8, 0.0), ("r3", 2.4, 2.4)];
    for (reader, x, y) in readers {
        app.create_reader(site, reader, x, y).await;
    }
    let mut rows = Vec::new();
    for i in 0..5 {
        for j in 0..3 {
            let (x, y) = (0.4 + 1.0 * f64::from(i), 0.4 + 0.8 * f64::from(j));
            let wobble = f64::from((i * 7 + j * 3) % 5) * 0.37;
            let mut rssi = serde_json::Map::new();
            for (reader, rx, ry) in readers {
                let d = ((x - rx) * (x - rx) + (y - ry) * (y - ry)).sqrt();
                rssi.insert(reader.into(), json!(-40.0 - 9.0 * d - wobble));
            }
            rows.push(json!({"x": x, "y": y, "rssi": rssi, "survey": if j % 2 == 0 { "north" } else { "south" }}));
        }
    }
    app.post_ok(
        &format!("/api/v1/sites/{site}/fingerprints/import"),
        &Value::Array(rows),
        StatusCode::CREATED,
    )
    .await;
    app.create_object(site, "guitar", &["E280-1190-A502"]).await;
    let anchor = app.create_object(site, "anchor", &["A0"]).await;
    app.put_ok(
        &format!("/api/v1/objects/{anchor}/reference"),
        &json!({"x": 1.4, "y": 1.2}),
    )
    .await;
    app.post_ok(
        &format!("/api/v1/sites/{site}/cameras"),
        &kinect_camera("kinect"),
        StatusCode::CREATED,
    )
    .await;
    app.post_ok(
        &format!("/api/v1/sites/{site}/devices"),
        &json!({"name": "dock", "kind": "llrp", "host": "127.0.0.1", "port": 5084,
                "antennas": {"1": "r1", "2": "r2"}, "enabled": false}),
        StatusCode::CREATED,
    )
    .await;
    app.put_ok(&format!("/api/v1/sites/{site}/floorplan"), &floor_plan())
        .await;
    site
}

/// A wall, the living room and the sofa in it.
fn floor_plan() -> Value {
    json!({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": [[0, 1.6], [3, 1.6]]}},
        {"type": "Feature", "properties": {"name": "living room"}, "geometry": {"type": "Polygon",
            "coordinates": [[[0, 0], [3, 0], [3, 1.6], [0, 1.6], [0, 0]]]}},
        {"type": "Feature", "properties": {"name": "sofa"}, "geometry": {"type": "Point", "coordinates": [1.5, 0.5]}}]})
}

fn assert_close(a: &Value, b: &Value, what: &str) {
    let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
    assert!((a - b).abs() <= 1e-9, "{what}: {a} vs {b}");
}

#[tokio::test]
async fn export_then_import_gives_the_same_leave_one_out_error() {
    let app = spawn_app().await;
    let site = furnished_site(&app, "home").await;
    let mut doc = app.get_ok(&format!("/api/v1/sites/{site}/export")).await;
    assert_eq!(doc["format"], "tagsight-site");
    assert_eq!(doc["fingerprints"].as_array().unwrap().len(), 15);
    assert_eq!(doc["devices"][0]["host"], "127.0.0.1");
    assert_eq!(doc["objects"][1]["reference"], json!({"x": 1.4, "y": 1.2}));
    assert!(doc["objects"][0].get("reference").is_none());
    assert!(doc["devices"][0].get("id").is_none());
    assert_eq!(doc["floorplan"], floor_plan());
    doc["site"]["name"] = json!("home, restored");
    let imported = app
        .post_ok("/api/v1/sites/import", &doc, StatusCode::CREATED)
        .await;
    let copy = imported["id"].as_i64().unwrap();
    assert_ne!(copy, site);
    assert_eq!(imported["fingerprints"], 15);
    assert_eq!(imported["devices"], 1);

    for query in ["", "?k=1", "?k=4&weighting=uniform"] {
        let path = |id: i64| format!("/api/v1/sites/{id}/fingerprints/evaluation{query}");
        let before = app.get_ok(&path(site)).await;
        let after = app.get_ok(&path(copy)).await;
        for stat in ["rmse_m", "mean_m", "p50_m", "p90_m", "max_m"] {
            assert_close(&before[stat], &after[stat], stat);
        }
        let (before, after) = (
            before["points"].as_array().unwrap(),
            after["points"].as_array().unwrap(),
        );
        assert_eq!(before.len(), after.len());
        for (b, a) in before.iter().zip(after) {
            assert_close(&b["error_m"], &a["error_m"], "a point's error");
        }
    }
    let again = app.get_ok(&format!("/api/v1/sites/{copy}/export")).await;
    for part in [
        "readers",
        "fingerprints",
        "objects",
        "cameras",
        "devices",
        "detectors",
        "floorplan",
    ] {
        assert_eq!(again[part], doc[part], "{part} survive the round trip");
    }
    let objects = app.get_ok(&format!("/api/v1/sites/{copy}/objects")).await;
    assert_eq!(objects[0]["tags"], json!(["E2801190A502"]));
}

#[tokio::test]
async fn import_is_all_or_nothing() {
    let app = spawn_app().await;
    let site = furnished_site(&app, "home").await;
    let doc = app.get_ok(&format!("/api/v1/sites/{site}/export")).await;
    let sites_before = app.get_ok("/api/v1/sites").await;

    // The same name: 409, and nothing of the document lands.
    let detail = assert_problem(
        app.post("/api/v1/sites/import", &doc).await,
        StatusCode::CONFLICT,
    )
    .await;
    assert!(detail.contains("site"), "{detail}");

    let mut bad = doc.clone();
    bad["site"]["name"] = json!("elsewhere");
    bad["fingerprints"][7]["rssi"]["r2"] = json!(12.0);
    let detail = assert_problem(
        app.post("/api/v1/sites/import", &bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.starts_with("fingerprints[7].rssi.r2"), "{detail}");

    let mut bad = doc.clone();
    bad["site"]["name"] = json!("elsewhere");
    bad["objects"][0]["tags"] = json!(["E1", "e1"]);
    let detail = assert_problem(
        app.post("/api/v1/sites/import", &bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.starts_with("objects[0].tags[1]"), "{detail}");

    let mut bad = doc.clone();
    bad["site"]["name"] = json!("elsewhere");
    bad["objects"][1]["reference"]["y"] = json!(9.0);
    let detail = assert_problem(
        app.post("/api/v1/sites/import", &bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.starts_with("objects[1].reference.y"), "{detail}");

    let mut bad = doc.clone();
    bad["site"]["name"] = json!("elsewhere");
    bad["detectors"] = json!([{"object": "piano", "model": {}, "summary": {}}]);
    let detail = assert_problem(
        app.post("/api/v1/sites/import", &bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("piano"), "{detail}");

    let mut bad = doc.clone();
    bad["site"]["name"] = json!("elsewhere");
    bad["detectors"] = json!([{"object": "guitar", "model": {"not": "a model"}, "summary": {}}]);
    let detail = assert_problem(
        app.post("/api/v1/sites/import", &bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.starts_with("detectors[0].model"), "{detail}");

    let mut bad = doc.clone();
    bad["site"]["name"] = json!("elsewhere");
    bad["floorplan"]["features"][2]["geometry"]["coordinates"] = json!([9.0, 0.5]);
    let detail = assert_problem(
        app.post("/api/v1/sites/import", &bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.starts_with("floorplan: "), "{detail}");

    let mut bad = doc;
    bad["format"] = json!("something-else");
    assert_problem(
        app.post("/api/v1/sites/import", &bad).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(app.get_ok("/api/v1/sites").await, sites_before);
}

#[tokio::test]
async fn a_fingerprint_listing_imports_back_as_json_and_as_csv() {
    let app = spawn_app().await;
    let site = furnished_site(&app, "home").await;
    let listing = app
        .get_ok(&format!("/api/v1/sites/{site}/fingerprints"))
        .await;
    let csv = app
        .client
        .get(app.url(&format!("/api/v1/sites/{site}/fingerprints")))
        .header("accept", "text/csv")
        .send()
        .await
        .unwrap();
    assert_eq!(csv.status(), StatusCode::OK);
    assert!(
        csv.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    let csv = csv.text().await.unwrap();
    assert!(csv.starts_with("x,y,z,survey,r1,r2,r3\n"), "{csv}");

    for (content_type, body) in [("application/json", listing.to_string()), ("text/csv", csv)] {
        let target = app
            .create_site_with(
                json!({"name": content_type, "width_m": 4.8, "length_m": 2.4, "k": 3}),
            )
            .await;
        for reader in ["r1", "r2", "r3"] {
            app.create_reader(target, reader, 0.0, 0.0).await;
        }
        let response = app
            .post_raw(
                &format!("/api/v1/sites/{target}/fingerprints/import"),
                content_type,
                body,
            )
            .await;
        let status = response.status();
        let text = response.text().await.unwrap();
        assert_eq!(status, StatusCode::CREATED, "{content_type}: {text}");
        let copied = app
            .get_ok(&format!("/api/v1/sites/{target}/fingerprints"))
            .await;
        let strip = |rows: &Value| -> Vec<Value> {
            rows.as_array()
                .unwrap()
                .iter()
                .map(|r| json!([r["x"], r["y"], r["z"], r["survey"], r["rssi"]]))
                .collect()
        };
        assert_eq!(strip(&copied), strip(&listing), "{content_type}");
    }
}

#[tokio::test]
async fn exporting_an_unknown_site_is_404() {
    let app = spawn_app().await;
    assert_problem(
        app.get("/api/v1/sites/4242/export").await,
        StatusCode::NOT_FOUND,
    )
    .await;
}
