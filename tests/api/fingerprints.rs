use reqwest::StatusCode;
use serde_json::json;

use crate::helpers::{assert_problem, spawn_app};

#[tokio::test]
async fn single_fingerprint_round_trip() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    app.create_reader(site, "r2", 4.0, 0.0).await;
    let body = json!({"x": 1.2, "y": 0.4, "survey": "north", "rssi": {"r1": -51.5, "r2": null}, "rssi_std": {"r1": 1.5}, "samples": 12});
    let created = app
        .post_ok(
            &format!("/api/v1/sites/{site}/fingerprints"),
            &body,
            StatusCode::CREATED,
        )
        .await;
    assert_eq!(created["z"], 0.0);
    assert_eq!(created["rssi"], json!({"r1": -51.5, "r2": null}));
    let north = app
        .get_ok(&format!("/api/v1/sites/{site}/fingerprints?survey=north"))
        .await;
    assert_eq!(north.as_array().unwrap().len(), 1);
    let south = app
        .get_ok(&format!("/api/v1/sites/{site}/fingerprints?survey=south"))
        .await;
    assert_eq!(south, json!([]));
    let id = created["id"].as_i64().unwrap();
    assert_eq!(
        app.delete(&format!("/api/v1/sites/{site}/fingerprints/{id}"))
            .await
            .status(),
        StatusCode::NO_CONTENT
    );
    assert_problem(
        app.delete(&format!("/api/v1/sites/{site}/fingerprints/{id}"))
            .await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

#[tokio::test]
async fn fingerprint_validation() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    let path = format!("/api/v1/sites/{site}/fingerprints");
    #[rustfmt::skip]
    let cases = [
        (json!({"x": 1, "y": 1, "rssi": {"ghost": -50}}), "unknown reader"),
        (json!({"x": 1, "y": 1, "rssi": {"r1": -150}}), "rssi.r1"),
        (json!({"x": 1, "y": 1, "rssi": {"r1": 3}}), "rssi.r1"),
        (json!({"x": 9, "y": 1, "rssi": {"r1": -50}}), "x must be on the site"),
        (json!({"x": 1, "y": 1, "rssi": {"r1": "-50"}}), "invalid type"),
    ];
    for (body, expected) in cases {
        let detail = assert_problem(
            app.post(&path, &body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
        )
        .await;
        assert!(detail.contains(expected), "{body}: {detail}");
    }
    // NaN cannot be written in JSON: a syntax error
    let response = app
        .post_raw(
            &path,
            "application/json",
            r#"{"x": 1, "y": 1, "rssi": {"r1": NaN}}"#,
        )
        .await;
    assert_problem(response, StatusCode::BAD_REQUEST).await;
    assert_problem(
        app.post(
            "/api/v1/sites/99/fingerprints",
            &json!({"x": 1, "y": 1, "rssi": {}}),
        )
        .await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

#[tokio::test]
async fn import_json_and_csv() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    app.create_reader(site, "r2", 4.0, 0.0).await;
    let path = format!("/api/v1/sites/{site}/fingerprints/import");
    let rows = json!([{"x": 0, "y": 0, "rssi": {"r1": -40, "r2": -80}}, {"x": 2, "y": 0, "rssi": {"r1": -60, "r2": -60}}]);
    assert_eq!(
        app.post_ok(&path, &rows, StatusCode::CREATED).await,
        json!({"imported": 2})
    );
    let csv = "x,y,z,survey,r1,r2\n0,2,0,east,-60,-85\n2,2,0,east,-70,\n";
    let response = app.post_raw(&path, "text/csv; charset=utf-8", csv).await;
    assert_eq!(response.status(), StatusCode::CREATED);
    let east = app
        .get_ok(&format!("/api/v1/sites/{site}/fingerprints?survey=east"))
        .await;
    assert_eq!(east[1]["rssi"], json!({"r1": -70.0, "r2": null}));
    assert_eq!(
        app.get_ok(&format!("/api/v1/sites/{site}/fingerprints"))
            .await
            .as_array()
            .unwrap()
            .len(),
        4
    );
}

#[tokio::test]
async fn import_is_all_or_nothing() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    let path = format!("/api/v1/sites/{site}/fingerprints/import");
    let csv = "x,y,z,survey,r1\n0,0,0,a,-40\n1,0,0,a,-45\n2,0,0,a,loud\n3,0,0,a,-55\n";
    let detail = assert_problem(
        app.post_raw(&path, "text/csv", csv).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("line 4"), "{detail}");
    let csv = "x,y,z,survey,r1\n0,0,0,a,-40\n1,0,0,a,-400\n";
    let detail = assert_problem(
        app.post_raw(&path, "text/csv", csv).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("[1].rssi.r1"), "{detail}");
    let rows =
        json!([{"x": 0, "y": 0, "rssi": {"r1": -40}}, {"x": 1, "y": 0, "rssi": {"nobody": -40}}]);
    assert_problem(
        app.post(&path, &rows).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(
        app.get_ok(&format!("/api/v1/sites/{site}/fingerprints"))
            .await,
        json!([])
    );
    assert_problem(
        app.post_raw(&path, "text/plain", "x").await,
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
    )
    .await;
    assert_problem(
        app.post_raw(&path, "application/json", "[{").await,
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert_problem(
        app.post_raw(&path, "application/json", "[]").await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
}

#[tokio::test]
async fn leave_one_out_evaluation() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let evaluation = app
        .get_ok(&format!("/api/v1/sites/{site}/fingerprints/evaluation?k=1"))
        .await;
    let points = evaluation["points"].as_array().unwrap();
    assert_eq!(points.len(), 4);
    // K=1: (0,0) [-40,-80] held out; nearest by L1 is (2,0) [-60,-60] (distance 40) vs (0,2)
    // [-60,-85] (distance 25): (0,2), 2 m away.
    let origin = points
        .iter()
        .find(|p| p["x"] == 0.0 && p["y"] == 0.0)
        .unwrap();
    assert_eq!(
        (
            origin["est_x"].as_f64().unwrap(),
            origin["est_y"].as_f64().unwrap()
        ),
        (0.0, 2.0)
    );
    assert!((origin["error_m"].as_f64().unwrap() - 2.0).abs() < 1e-9);
    assert!(evaluation["rmse_m"].as_f64().unwrap() >= evaluation["mean_m"].as_f64().unwrap());
    let response = app
        .get(&format!(
            "/api/v1/sites/{site}/fingerprints/evaluation?weighting=nearest"
        ))
        .await;
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    let response = app
        .get(&format!(
            "/api/v1/sites/{site}/fingerprints/evaluation?k=zero"
        ))
        .await;
    assert_problem(response, StatusCode::BAD_REQUEST).await;
}

#[tokio::test]
async fn locate_matches_the_survey() {
    let app = spawn_app().await;
    let site = app.surveyed_site("lab").await;
    let path = format!("/api/v1/sites/{site}/locate");
    // an exact match of (2,0) is returned as is
    let fix = app
        .post_ok(
            &path,
            &json!({"rssi": {"r1": -60, "r2": -60}}),
            StatusCode::OK,
        )
        .await;
    assert_eq!(
        (fix["x"].as_f64().unwrap(), fix["y"].as_f64().unwrap()),
        (2.0, 0.0)
    );
    // k=2 uniform between (0,0) [d=10] and (0,2) [d=15] gives their midpoint (0,1)
    let fix = app
        .post_ok(
            &path,
            &json!({"rssi": {"r1": -50, "r2": -80}, "k": 2, "weighting": "uniform"}),
            StatusCode::OK,
        )
        .await;
    assert!(
        (fix["x"].as_f64().unwrap()).abs() < 1e-9
            && (fix["y"].as_f64().unwrap() - 1.0).abs() < 1e-9,
        "{fix}"
    );
    assert_eq!(fix["neighbors"].as_array().unwrap().len(), 2);
    assert!(fix["error_m"].as_f64().unwrap() > 0.0);
    let detail = assert_problem(
        app.post(&path, &json!({"rssi": {"r9": -50}})).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("r9"), "{detail}");
    let detail = assert_problem(
        app.post(&path, &json!({"rssi": {}})).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("unknown"), "{detail}");
    let empty = app.create_site("empty").await;
    app.create_reader(empty, "r1", 0.0, 0.0).await;
    let detail = assert_problem(
        app.post(
            &format!("/api/v1/sites/{empty}/locate"),
            &json!({"rssi": {"r1": -50}}),
        )
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("no fingerprints"), "{detail}");
}

#[tokio::test]
async fn float_noise_on_the_site_edge_is_clamped_not_refused() {
    let app = spawn_app().await;
    let site = app
        .create_site_with(json!({"name": "room", "width_m": 4.8, "length_m": 2.4}))
        .await;
    app.create_reader(site, "r1", 0.0, 0.0).await;
    let path = format!("/api/v1/sites/{site}/fingerprints");
    let body = json!({"x": 4.8, "y": 0.1 + 0.2 + 2.1, "rssi": {"r1": -50.0}});
    assert_eq!(0.1 + 0.2 + 2.1, 2.4000000000000004);
    let stored = app.post_ok(&path, &body, StatusCode::CREATED).await;
    assert_eq!(stored["y"], 2.4);
    let body = json!({"x": 4.8, "y": 2.402, "rssi": {"r1": -50.0}});
    let detail = assert_problem(
        app.post(&path, &body).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.starts_with("y must be on the site"), "{detail}");
}
