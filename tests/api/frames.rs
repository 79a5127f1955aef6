//! Frames through the fused pipeline over HTTP, with scenes and readings from the simulator.

use std::io::Cursor;
use std::time::Duration;

use futures_util::StreamExt;
use image::{DynamicImage, ImageBuffer, ImageFormat, Luma, RgbImage};
use rand::SeedableRng;
use reqwest::StatusCode;
use reqwest::multipart::{Form, Part};
use serde_json::{Value, json};
use tagsight::geometry::PixelRect;
use tagsight::sim::SimSite;
use tagsight::sim::scene::{Frame, GuitarPlacement, Scene, SceneConfig, View};
use tagsight::vision::recipe::{self, RecipeOptions};
use tagsight::vision::{HogParams, ObjectDetector};
use tokio_tungstenite::tungstenite::Message;

use crate::helpers::{TestApp, assert_problem, spawn_app, spawn_app_with};

pub const EPC: &str = "E2801190A5021F80055817CA";

/// Encoded PNG images.
type Encoded = Vec<Vec<u8>>;

pub fn png(image: DynamicImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    image
        .write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png)
        .unwrap();
    bytes
}

fn crop(rgb: &RgbImage, rect: PixelRect) -> Vec<u8> {
    let view = image::imageops::crop_imm(
        rgb,
        rect.x as u32,
        rect.y as u32,
        rect.w as u32,
        rect.h as u32,
    )
    .to_image();
    png(DynamicImage::ImageRgb8(view))
}

pub fn frame_form(frame: &Frame) -> Form {
    Form::new()
        .part(
            "rgb",
            Part::bytes(png(DynamicImage::ImageRgb8(frame.rgb.clone()))).file_name("rgb.png"),
        )
        .part(
            "depth",
            Part::bytes(png(DynamicImage::ImageLuma16(frame.depth.clone()))).file_name("depth.png"),
        )
}

pub fn camera_json(config: &SceneConfig) -> Value {
    tagsight::demo::camera_resource(config)
}

/// The paper's site through the API: readers and the four surveys of the simulated room.
pub async fn paper_site(app: &TestApp, sim: &SimSite) -> i64 {
    let site = app
        .create_site_with(json!({"name": "paper", "width_m": 4.8, "length_m": 2.4}))
        .await;
    for reader in sim.readers() {
        let [x, y, z] = reader.antenna.position_m;
        let body = json!({"name": reader.name, "x": x, "y": y, "z": z});
        app.post_ok(
            &format!("/api/v1/sites/{site}/readers"),
            &body,
            StatusCode::CREATED,
        )
        .await;
    }
    app.post_ok(
        &format!("/api/v1/sites/{site}/fingerprints/import"),
        &tagsight::demo::survey_resource(sim, 7),
        StatusCode::CREATED,
    )
    .await;
    site
}

/// Positive crops per view and negative crops away from the guitar, from random scenes.
fn training_samples(config: &SceneConfig, scenes: u64) -> (Encoded, Encoded, Encoded) {
    let (mut frontal, mut side, mut negative) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 0..scenes {
        let frame = Scene::random(config, 1000 + seed).render();
        let Some(bbox) = frame.truth.bbox else {
            continue;
        };
        if frame.truth.visible_fraction > 0.9 && bbox.h >= 60 && bbox.w >= 8 {
            match frame.truth.view {
                View::Front => frontal.push(crop(&frame.rgb, bbox)),
                View::Side => side.push(crop(&frame.rgb, bbox)),
                View::Back => {}
            }
        }
        // the half of the image the guitar is not in is a negative scene
        let half = if bbox.x + bbox.w / 2 > 320 {
            PixelRect::new(0, 0, 300, 480)
        } else {
            PixelRect::new(340, 0, 300, 480)
        };
        if bbox.intersect(&half).is_empty() {
            negative.push(crop(&frame.rgb, half));
        }
    }
    (frontal, side, negative)
}

async fn upload_samples(app: &TestApp, object: i64, label: &str, images: Vec<Vec<u8>>) -> Value {
    let mut form = Form::new().text("label", label.to_owned());
    for (i, image) in images.into_iter().enumerate() {
        form = form.part("image", Part::bytes(image).file_name(format!("{i}.png")));
    }
    let response = app
        .client
        .post(app.url(&format!("/api/v1/objects/{object}/samples")))
        .multipart(form)
        .send()
        .await
        .unwrap();
    let status = response.status();
    let text = response.text().await.unwrap();
    assert_eq!(status, StatusCode::CREATED, "{label}: {text}");
    serde_json::from_str(&text).unwrap()
}

/// The detector the API stored for `object` is the one `vision::recipe` (the eval's recipe)
/// trains on the same images: weights, threshold and calibration alike.
async fn assert_same_detector_as_the_recipe(
    app: &TestApp,
    object: i64,
    (frontal, side, negative): (Encoded, Encoded, Encoded),
) {
    let stored = app
        .state()
        .store
        .latest_detector(object)
        .await
        .unwrap()
        .expect("a stored detector");
    let from_api: ObjectDetector = serde_json::from_str(&stored.model_json).unwrap();
    let direct = tokio::task::spawn_blocking(move || {
        let decode = |images: &Encoded| -> Vec<RgbImage> {
            images
                .iter()
                .map(|bytes| image::load_from_memory(bytes).unwrap().to_rgb8())
                .collect()
        };
        let (frontal, side, negative) = (decode(&frontal), decode(&side), decode(&negative));
        recipe::train_object_detector(
            &recipe::image_refs(&frontal),
            &recipe::image_refs(&side),
            &recipe::image_refs(&negative),
            &HogParams::PAPER,
            &RecipeOptions::default(),
        )
        .unwrap()
    })
    .await
    .unwrap();
    assert!(from_api.calibration.is_some(), "{from_api:?}");
    assert_eq!(from_api, direct.detector);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_frame_finds_the_object_near_its_rfid_fix() {
    let app = spawn_app().await;
    let config = SceneConfig::default();
    let sim = SimSite::paper(11);
    let site = paper_site(&app, &sim).await;
    let body = json!({"name": "guitar", "tags": [EPC], "width_m": 0.4, "height_m": 1.0});
    let object = app
        .post_ok(
            &format!("/api/v1/sites/{site}/objects"),
            &body,
            StatusCode::CREATED,
        )
        .await["id"]
        .as_i64()
        .unwrap();
    let camera = app
        .post_ok(
            &format!("/api/v1/sites/{site}/cameras"),
            &camera_json(&config),
            StatusCode::CREATED,
        )
        .await["id"]
        .as_i64()
        .unwrap();

    let (frontal, side, negative) = training_samples(&config, 120);
    assert!(
        frontal.len() >= 10 && side.len() >= 10 && negative.len() >= 10,
        "{} {} {}",
        frontal.len(),
        side.len(),
        negative.len()
    );
    let uploaded = (frontal.clone(), side.clone(), negative.clone());
    upload_samples(&app, object, "frontal", frontal).await;
    upload_samples(&app, object, "side", side).await;
    let counts = upload_samples(&app, object, "negative", negative).await;
    assert!(counts["negative"].as_i64().unwrap() >= 10);
    assert_problem(
        app.get(&format!("/api/v1/objects/{object}/detector")).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    let trained = app
        .post_ok(
            &format!("/api/v1/objects/{object}/detector/train"),
            &json!({}),
            StatusCode::OK,
        )
        .await;
    assert_eq!(trained["version"], 1);
    // Held out of 120 renders per view, with the threshold chosen for the best F1: that F1 is
    // high, and neither precision nor recall is given up for it (the frame search below is the
    // real check).
    let held_out = &trained["held_out"];
    let (precision, recall) = (
        held_out["precision"].as_f64().unwrap(),
        held_out["recall"].as_f64().unwrap(),
    );
    assert!(
        2.0 * precision * recall / (precision + recall) > 0.85 && precision.min(recall) > 0.75,
        "{trained}"
    );
    assert_same_detector_as_the_recipe(&app, object, uploaded).await;
    assert!(
        trained["views"]["frontal"]["train_accuracy"]
            .as_f64()
            .unwrap()
            > 0.9,
        "{trained}"
    );
    assert_eq!(
        app.get_ok(&format!("/api/v1/objects/{object}/detector"))
            .await["version"],
        1
    );

    // The guitar stands at (2.4, 1.2) facing the camera; its tag is read where it stands.
    let (x, y) = (2.4, 1.2);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let reads = sim
        .on_day(1)
        .reads(&sim.tag_at(x, y, 180.0), 1_767_261_600_000, 1000, &mut rng);
    let readings: Vec<Value> = reads
        .iter()
        .map(|r| json!({"epc": EPC, "reader": sim.readers()[r.reader].name, "rssi_dbm": r.rssi_dbm,
                        "timestamp": chrono::DateTime::from_timestamp_millis(r.timestamp_ms).unwrap()}))
        .collect();
    assert_eq!(
        app.post_readings(site, Value::Array(readings))
            .await
            .status(),
        StatusCode::ACCEPTED
    );
    let rfid = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert_eq!(rfid["source"], "rfid");

    let (mut socket, _) =
        tokio_tungstenite::connect_async(app.ws_url(&format!("/api/v1/sites/{site}/stream")))
            .await
            .unwrap();
    tokio::time::sleep(Duration::from_millis(50)).await;
    let frame = Scene::with_guitar(
        &config,
        GuitarPlacement {
            x,
            y,
            yaw_rad: std::f64::consts::PI,
        },
        77,
    )
    .render();
    let form = frame_form(&frame).text("timestamp", "2026-01-01T10:00:01Z");
    let response = app
        .client
        .post(app.url(&format!("/api/v1/cameras/{camera}/frames?wait=true")))
        .multipart(form)
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::OK);
    let result: Value = response.json().await.unwrap();
    assert_eq!(result["status"], "done", "{result}");
    let detection = &result["detections"][0];
    assert_eq!(detection["object_id"], object, "{result}");
    assert_eq!(detection["source"], "depth");
    let error = (detection["x"].as_f64().unwrap() - x).hypot(detection["y"].as_f64().unwrap() - y);
    assert!(error < 0.25, "vision fix {error:.3} m off: {result}");
    let truth = frame.truth.bbox.unwrap();
    let bbox = &detection["bbox"];
    let found = PixelRect::new(
        bbox["x"].as_i64().unwrap() as i32,
        bbox["y"].as_i64().unwrap() as i32,
        bbox["w"].as_i64().unwrap() as i32,
        bbox["h"].as_i64().unwrap() as i32,
    );
    assert!(found.iou(&truth) >= 0.5, "{found:?} vs {truth:?}");
    for stage in ["decode", "rfid", "depth", "hog", "total"] {
        assert!(result["timings_ms"][stage].as_f64().unwrap() >= 0.0);
    }

    let mut saw_frame = false;
    let mut saw_vision_location = false;
    while !(saw_frame && saw_vision_location) {
        let message = tokio::time::timeout(Duration::from_secs(5), socket.next())
            .await
            .expect("events")
            .unwrap()
            .unwrap();
        let Message::Text(text) = message else {
            continue;
        };
        let event: Value = serde_json::from_str(&text).unwrap();
        saw_frame |= event["type"] == "frame" && event["frame_id"] == result["frame_id"];
        saw_vision_location |= event["type"] == "location" && event["source"] == "depth";
    }
    let location = app
        .get_ok(&format!(
            "/api/v1/objects/{object}/location?from_x=0&from_y=1.2&heading_deg=90"
        ))
        .await;
    assert_eq!(location["source"], "depth");
    assert_eq!(location["frame_id"], result["frame_id"]);
    assert_eq!(location["clock"], 12, "straight ahead along +x");
    let stored = app
        .get_ok(&format!(
            "/api/v1/cameras/{camera}/frames/{}",
            result["frame_id"]
        ))
        .await;
    assert_eq!(stored["detections"], result["detections"]);
    let image = app
        .get(&format!(
            "/api/v1/cameras/{camera}/frames/{}/rgb",
            result["frame_id"]
        ))
        .await;
    assert_eq!(image.headers()["content-type"], "image/png");
}

async fn post_frame(app: &TestApp, camera: i64, form: Form) -> reqwest::Response {
    app.client
        .post(app.url(&format!("/api/v1/cameras/{camera}/frames")))
        .multipart(form)
        .send()
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_frames_get_4xx() {
    let app = spawn_app().await;
    let config = SceneConfig::default();
    let site = app
        .create_site_with(json!({"name": "paper", "width_m": 4.8, "length_m": 2.4}))
        .await;
    let camera = app
        .post_ok(
            &format!("/api/v1/sites/{site}/cameras"),
            &camera_json(&config),
            StatusCode::CREATED,
        )
        .await["id"]
        .as_i64()
        .unwrap();
    let rgb = png(DynamicImage::ImageRgb8(RgbImage::new(640, 480)));

    let small = png(DynamicImage::ImageRgb8(RgbImage::new(320, 240)));
    let detail = assert_problem(
        post_frame(&app, camera, Form::new().part("rgb", Part::bytes(small))).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("640x480"), "{detail}");

    let depth8 = png(DynamicImage::ImageLuma8(image::GrayImage::new(640, 480)));
    let form = Form::new()
        .part("rgb", Part::bytes(rgb.clone()))
        .part("depth", Part::bytes(depth8));
    let detail = assert_problem(
        post_frame(&app, camera, form).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("16-bit"), "{detail}");

    // Regression: a frame dated far ahead would outrank every present fix.
    let future = Form::new()
        .part("rgb", Part::bytes(rgb.clone()))
        .text("timestamp", "9999-01-01T00:00:00Z");
    let detail = assert_problem(
        post_frame(&app, camera, future).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("timestamp is"), "{detail}");

    // Regression (#13): bytes after the image's end were kept and served back with it.
    let mut padded = rgb.clone();
    padded.extend(std::iter::repeat_n(0xAB_u8, 64 * 1024));
    let detail = assert_problem(
        post_frame(&app, camera, Form::new().part("rgb", Part::bytes(padded))).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("65536 bytes follow the end"), "{detail}");
    assert_eq!(app.state().vision.kept_image_bytes(), 0, "nothing was kept");

    let truncated = rgb[..rgb.len() / 2].to_vec();
    let detail = assert_problem(
        post_frame(
            &app,
            camera,
            Form::new().part("rgb", Part::bytes(truncated)),
        )
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("corrupt or truncated"), "{detail}");

    assert_problem(
        post_frame(&app, camera, Form::new().text("note", "hi")).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_problem(
        post_frame(
            &app,
            camera,
            Form::new().part("rgb", Part::bytes(b"GIF89a....".to_vec())),
        )
        .await,
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
    )
    .await;
    assert_problem(
        post_frame(&app, 999, Form::new().part("rgb", Part::bytes(rgb.clone()))).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    let response = app
        .post(&format!("/api/v1/cameras/{camera}/frames"), &json!({}))
        .await;
    assert_problem(response, StatusCode::UNSUPPORTED_MEDIA_TYPE).await;
    let response = app
        .client
        .post(app.url(&format!("/api/v1/cameras/{camera}/frames?mode=psychic")))
        .multipart(Form::new().part("rgb", Part::bytes(rgb)))
        .send()
        .await
        .unwrap();
    assert_problem(response, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_problem(
        app.get(&format!("/api/v1/cameras/{camera}/frames/12345"))
            .await,
        StatusCode::NOT_FOUND,
    )
    .await;
    assert_problem(
        app.get("/api/v1/no-such-thing").await,
        StatusCode::NOT_FOUND,
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_answers_503_with_retry_after() {
    let app = spawn_app_with(tagsight::app::Settings {
        workers: 1,
        queue_per_worker: 1,
        ..Default::default()
    })
    .await;
    let site = app
        .create_site_with(json!({"name": "paper", "width_m": 4.8, "length_m": 2.4}))
        .await;
    let camera = app
        .post_ok(
            &format!("/api/v1/sites/{site}/cameras"),
            &camera_json(&SceneConfig::default()),
            StatusCode::CREATED,
        )
        .await["id"]
        .as_i64()
        .unwrap();
    // incompressible noise makes every decode take a while
    let noise: RgbImage = ImageBuffer::from_fn(640, 480, |x, y| {
        image::Rgb([
            (x * 31 + y * 17) as u8 ^ (x * y) as u8,
            (x ^ y) as u8,
            (x * 7 + y * 3) as u8,
        ])
    });
    let rgb = png(DynamicImage::ImageRgb8(noise));
    let depth: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_fn(640, 480, |x, y| Luma([((x * 131 + y * 977) % 4000) as u16]));
    let depth = png(DynamicImage::ImageLuma16(depth));
    let uploads = (0..24).map(|_| {
        let form = Form::new()
            .part("rgb", Part::bytes(rgb.clone()))
            .part("depth", Part::bytes(depth.clone()));
        post_frame(&app, camera, form)
    });
    let responses = futures_util::future::join_all(uploads).await;
    let busy: Vec<_> = responses
        .iter()
        .filter(|r| r.status() == StatusCode::SERVICE_UNAVAILABLE)
        .collect();
    assert!(!busy.is_empty(), "some uploads must find the queue full");
    assert!(busy.iter().all(|r| r.headers()["retry-after"] == "1"));
    assert!(
        responses.iter().any(|r| r.status() == StatusCode::ACCEPTED),
        "and some get through"
    );
}

/// A page that opens between frames asks for the camera's latest result instead of waiting for
/// the next frame event (#14).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_latest_frame_of_a_camera_is_its_newest_processed_one() {
    let app = spawn_app().await;
    let site = app
        .create_site_with(json!({"name": "paper", "width_m": 4.8, "length_m": 2.4}))
        .await;
    let camera = app
        .post_ok(
            &format!("/api/v1/sites/{site}/cameras"),
            &camera_json(&SceneConfig::default()),
            StatusCode::CREATED,
        )
        .await["id"]
        .as_i64()
        .unwrap();
    let latest = format!("/api/v1/cameras/{camera}/frames/latest");
    let detail = assert_problem(app.get(&latest).await, StatusCode::NOT_FOUND).await;
    assert!(detail.contains("no processed frame"), "{detail}");
    let detail = assert_problem(
        app.get("/api/v1/cameras/999/frames/latest").await,
        StatusCode::NOT_FOUND,
    )
    .await;
    assert!(detail.contains("camera"), "{detail}");

    let rgb = png(DynamicImage::ImageRgb8(RgbImage::new(640, 480)));
    let mut results = Vec::new();
    for _ in 0..2 {
        let response = app
            .client
            .post(app.url(&format!("/api/v1/cameras/{camera}/frames?wait=true")))
            .multipart(Form::new().part("rgb", Part::bytes(rgb.clone())))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        results.push(response.json::<Value>().await.unwrap());
    }
    let answer = app.get(&latest).await;
    assert_eq!(answer.status(), StatusCode::OK);
    assert_eq!(answer.headers()["content-type"], "application/json");
    let answer: Value = answer.json().await.unwrap();
    assert_eq!(
        answer, results[1],
        "the newer of the two frames, as it was answered"
    );
    assert_ne!(answer["frame_id"], results[0]["frame_id"]);

    // A frame still queued is not the latest result: only processed frames are.
    let queued = app
        .client
        .post(app.url(&format!("/api/v1/cameras/{camera}/frames")))
        .multipart(Form::new().part("rgb", Part::bytes(rgb)))
        .send()
        .await
        .unwrap();
    assert_eq!(queued.status(), StatusCode::ACCEPTED);
    let queued_id = queued.json::<Value>().await.unwrap()["frame_id"].clone();
    let newest: Value = app.get_ok(&latest).await;
    assert_eq!(newest["status"], "done", "{newest}");
    assert!(
        newest["frame_id"] == results[1]["frame_id"] || newest["frame_id"] == queued_id,
        "{newest}"
    );
}
