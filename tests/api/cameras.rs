use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::helpers::{assert_problem, spawn_app};

/// A Kinect v1 at (2.4, -0.5, 1.5) looking along +y, tilted 30 degrees down.
pub fn kinect_camera(name: &str) -> Value {
    let tilt = 30f64.to_radians();
    let (s, c) = tilt.sin_cos();
    // camera x = world x; camera z (forward) = (0, cos, -sin); camera y (down) = z x x
    let rotation = [[1.0, 0.0, 0.0], [0.0, -s, -c], [0.0, c, -s]];
    let centre = [2.4, -0.5, 1.5];
    let translation: Vec<f64> = (0..3)
        .map(|i| -(0..3).map(|j| rotation[i][j] * centre[j]).sum::<f64>())
        .collect();
    json!({
        "name": name, "width": 640, "height": 480,
        "intrinsics": {"fx": 529.215, "fy": 525.564, "cx": 328.943, "cy": 267.481},
        "world_to_camera": {"rotation": rotation, "translation": translation},
    })
}

#[tokio::test]
async fn cameras_are_validated_and_stored() {
    let app = spawn_app().await;
    let site = app.create_site("lab").await;
    let path = format!("/api/v1/sites/{site}/cameras");
    let camera = app
        .post_ok(&path, &kinect_camera("kinect"), StatusCode::CREATED)
        .await;
    assert_eq!(camera["depth_scale_m"], 0.001);
    let id = camera["id"].as_i64().unwrap();
    assert_eq!(
        app.get_ok(&format!("/api/v1/cameras/{id}")).await["name"],
        "kinect"
    );
    assert_eq!(app.get_ok(&path).await.as_array().unwrap().len(), 1);
    assert_problem(
        app.post(&path, &kinect_camera("kinect")).await,
        StatusCode::CONFLICT,
    )
    .await;

    let mut bad_focal = kinect_camera("a");
    bad_focal["intrinsics"]["fx"] = json!(-1.0);
    let detail = assert_problem(
        app.post(&path, &bad_focal).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(
        detail.contains("focal") || detail.contains("fx"),
        "{detail}"
    );
    let mut reflection = kinect_camera("b");
    reflection["world_to_camera"]["rotation"] = json!([[-1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    assert_problem(
        app.post(&path, &reflection).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    let mut skewed = kinect_camera("c");
    skewed["world_to_camera"]["rotation"] = json!([[1, 0.01, 0], [0, 1, 0], [0, 0, 1]]);
    assert_problem(
        app.post(&path, &skewed).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    let mut tiny = kinect_camera("d");
    tiny["width"] = json!(0);
    assert_problem(
        app.post(&path, &tiny).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;

    assert_eq!(
        app.delete(&format!("/api/v1/cameras/{id}")).await.status(),
        StatusCode::NO_CONTENT
    );
    assert_problem(
        app.get(&format!("/api/v1/cameras/{id}")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
}
