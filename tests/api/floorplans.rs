use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::helpers::{assert_problem, spawn_app};

/// On the 4 m x 3 m test site: a living room over the middle, the sofa beside (2, 2), a door in
/// a corner and one wall.
fn plan() -> Value {
    json!({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "living room"}, "geometry": {"type": "Polygon",
            "coordinates": [[[1, 1], [3, 1], [3, 3], [1, 3], [1, 1]]]}},
        {"type": "Feature", "properties": {"name": "sofa"}, "geometry": {"type": "Point", "coordinates": [2.3, 2.0]}},
        {"type": "Feature", "properties": {"name": "door"}, "geometry": {"type": "Point", "coordinates": [0, 0]}},
        {"type": "Feature", "properties": null, "geometry": {"type": "LineString", "coordinates": [[0, 1], [1, 1]]}},
    ]})
}

#[tokio::test]
async fn a_plan_is_stored_and_names_the_answers() {
    let app = spawn_app().await;
    let site = app.surveyed_site("home").await;
    let path = format!("/api/v1/sites/{site}/floorplan");
    let detail = assert_problem(app.get(&path).await, StatusCode::NOT_FOUND).await;
    assert!(detail.contains("no floor plan"), "{detail}");
    let object = app.create_object(site, "guitar", &["E1"]).await;

    let response = app.put(&path, &plan()).await;
    assert_eq!(response.status(), StatusCode::OK);
    assert_eq!(response.json::<Value>().await.unwrap(), plan());
    assert_eq!(app.get_ok(&path).await, plan());

    let readings = json!([
        {"epc": "E1", "reader": "r1", "rssi_dbm": -70.0},
        {"epc": "E1", "reader": "r2", "rssi_dbm": -70.0},
    ]);
    app.post_readings(site, readings).await;
    // the guitar is at (2, 2): in the living room, 0.3 m from the sofa; from (0, 2) facing +y
    // it is 2 m away at 3 o'clock
    let location = app
        .get_ok(&format!(
            "/api/v1/objects/{object}/location?from_x=0&from_y=2"
        ))
        .await;
    assert_eq!(location["zone"], "living room");
    assert_eq!(location["near"], "sofa");
    let phrase = location["phrase"].as_str().unwrap();
    assert!(
        phrase.starts_with(
            "guitar: in the living room, at the sofa, 2 metres at 3 o'clock, within about "
        ),
        "{phrase}"
    );
    let listed = app.get_ok(&format!("/api/v1/sites/{site}/objects")).await;
    assert_eq!(listed[0]["location"]["zone"], "living room");

    // A new plan is in force at once: the sofa moved away and no zone holds the guitar.
    let mut moved = plan();
    moved["features"][0]["geometry"]["coordinates"] = json!([[[0, 0], [1, 0], [1, 1], [0, 0]]]);
    moved["features"][1]["geometry"]["coordinates"] = json!([4, 3]);
    assert_eq!(app.put(&path, &moved).await.status(), StatusCode::OK);
    let location = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(location["zone"], json!(null));
    assert_eq!(location["near"], json!(null));

    // Deleting the site takes its plan with it.
    assert_eq!(
        app.delete(&format!("/api/v1/sites/{site}")).await.status(),
        StatusCode::NO_CONTENT
    );
    assert_problem(app.get(&path).await, StatusCode::NOT_FOUND).await;
}

#[tokio::test]
async fn bad_plans_get_a_clear_422() {
    let app = spawn_app().await;
    let site = app.create_site("home").await;
    let path = format!("/api/v1/sites/{site}/floorplan");
    let mut open_ring = plan();
    open_ring["features"][0]["geometry"]["coordinates"][0][4] = json!([1, 2]);
    let mut twice = plan();
    twice["features"][2]["properties"]["name"] = json!("Sofa");
    let mut off_site = plan();
    off_site["features"][2]["geometry"]["coordinates"] = json!([5, 1]);
    let mut unnamed_zone = plan();
    unnamed_zone["features"][0]["properties"] = json!({});
    #[rustfmt::skip]
    let cases = [
        (open_ring, "not closed"),
        (twice, "already named"),
        (off_site, "outside the site"),
        (unnamed_zone, "needs a name"),
        (json!({"type": "FeatureCollection"}), "features"),
        (json!([1, 2]), "FeatureCollection"),
    ];
    for (body, expected) in cases {
        let detail = assert_problem(
            app.put(&path, &body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
        )
        .await;
        assert!(detail.contains(expected), "{body}: {detail}");
    }
    assert_problem(app.get(&path).await, StatusCode::NOT_FOUND).await;
    assert_problem(
        app.put("/api/v1/sites/4242/floorplan", &plan()).await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

#[tokio::test]
async fn objects_are_found_by_name_across_sites_in_any_case() {
    let app = spawn_app().await;
    let home = app.surveyed_site("home").await;
    let studio = app.create_site("studio").await;
    let guitar = app.create_object(home, "Guitar", &["E1"]).await;
    let other = app.create_object(studio, "guitar", &["E2"]).await;
    app.create_object(studio, "cello", &["E3"]).await;
    let readings = json!([
        {"epc": "E1", "reader": "r1", "rssi_dbm": -70.0},
        {"epc": "E1", "reader": "r2", "rssi_dbm": -70.0},
    ]);
    app.post_readings(home, readings).await;

    let found = app.get_ok("/api/v1/objects?name=GUITAR").await;
    let ids: Vec<i64> = found
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["id"].as_i64().unwrap())
        .collect();
    assert_eq!(ids, [guitar, other]);
    let age = found[0]["location"]["age_s"].as_f64().unwrap();
    assert!((0.0..5.0).contains(&age), "{age}");
    assert_eq!(found[1]["location"], json!(null), "never heard");
    assert_eq!(
        app.get_ok("/api/v1/objects")
            .await
            .as_array()
            .unwrap()
            .len(),
        3
    );
    assert_eq!(app.get_ok("/api/v1/objects?name=banjo").await, json!([]));
    let in_home = app
        .get_ok(&format!("/api/v1/sites/{home}/objects?name=%20guitar"))
        .await;
    assert_eq!(in_home.as_array().unwrap().len(), 1);
}
