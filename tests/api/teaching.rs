//! Teaching from live frames over HTTP: boxes drawn on kept frames, RFID-assisted proposals on
//! simulated scenes, and negatives from frames in which the tag is heard out of view.

use chrono::{DateTime, Duration, Utc};
use image::{DynamicImage, RgbImage};
use rand::SeedableRng;
use reqwest::StatusCode;
use reqwest::multipart::{Form, Part};
use serde_json::{Value, json};
use tagsight::fusion::teaching::ProposedView;
use tagsight::geometry::PixelRect;
use tagsight::sim::SimSite;
use tagsight::sim::scene::{GuitarPlacement, Scene, SceneConfig};
use tagsight::store::{NewProposal, PROPOSALS_KEPT_PER_OBJECT};
use tagsight::tracking::vision::IMAGES_KEPT_PER_CAMERA;

use crate::frames::{EPC, camera_json, frame_form, paper_site, png};
use crate::helpers::{TestApp, assert_problem, spawn_app};

/// When the simulated tag reads start: 2026-01-01T10:00:00Z.
const READS_START_MS: i64 = 1_767_261_600_000;

fn at(seconds_after_reads: i64) -> String {
    let at = DateTime::<Utc>::from_timestamp_millis(READS_START_MS).unwrap()
        + Duration::seconds(seconds_after_reads);
    at.to_rfc3339()
}

async fn create(app: &TestApp, path: &str, body: &Value) -> i64 {
    app.post_ok(path, body, StatusCode::CREATED).await["id"]
        .as_i64()
        .unwrap()
}

async fn guitar(app: &TestApp, site: i64, epc: &str) -> i64 {
    let body = json!({"name": "guitar", "tags": [epc], "width_m": 0.4, "height_m": 1.0});
    create(app, &format!("/api/v1/sites/{site}/objects"), &body).await
}

/// Posts a frame and waits for its result; returns the frame id.
async fn post_frame(app: &TestApp, camera: i64, form: Form, mode: &str) -> i64 {
    let response = app
        .client
        .post(app.url(&format!(
            "/api/v1/cameras/{camera}/frames?wait=true&mode={mode}"
        )))
        .multipart(form)
        .send()
        .await
        .unwrap();
    let status = response.status();
    let body: Value = response.json().await.unwrap();
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(body["status"], "done", "{body}");
    body["frame_id"].as_i64().unwrap()
}

/// A plain 640x480 frame without depth, coloured by `shade` so each is another image.
fn flat_frame(shade: u8) -> Form {
    let rgb = RgbImage::from_fn(640, 480, |x, y| {
        image::Rgb([shade, (x % 256) as u8, (y % 256) as u8])
    });
    Form::new().part(
        "rgb",
        Part::bytes(png(DynamicImage::ImageRgb8(rgb))).file_name("rgb.png"),
    )
}

/// Reads of the guitar's tag standing at (x, y) for a second, posted to the site.
async fn hear_tag_at(app: &TestApp, sim: &SimSite, site: i64, x: f64, y: f64) {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let reads = sim
        .on_day(1)
        .reads(&sim.tag_at(x, y, 180.0), READS_START_MS, 1000, &mut rng);
    let readings: Vec<Value> = reads
        .iter()
        .map(|r| json!({"epc": EPC, "reader": sim.readers()[r.reader].name, "rssi_dbm": r.rssi_dbm,
                        "timestamp": DateTime::<Utc>::from_timestamp_millis(r.timestamp_ms).unwrap()}))
        .collect();
    assert_eq!(
        app.post_readings(site, Value::Array(readings))
            .await
            .status(),
        StatusCode::ACCEPTED
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_box_drawn_on_a_kept_frame_becomes_a_sample() {
    let app = spawn_app().await;
    let site = app.create_site("home").await;
    let other_site = app.create_site("office").await;
    let object = app.create_object(site, "guitar", &[EPC]).await;
    let stranger = app
        .create_object(other_site, "lamp", &["E2801190A5021F80055817CB"])
        .await;
    let camera = create(
        &app,
        &format!("/api/v1/sites/{site}/cameras"),
        &camera_json(&SceneConfig::default()),
    )
    .await;
    let frame = post_frame(&app, camera, flat_frame(9), "rfid").await;
    let samples = format!("/api/v1/cameras/{camera}/frames/{frame}/samples");

    let body = json!({"object": object, "label": "frontal",
                      "box": {"x": 100, "y": 50, "width": 32, "height": 80}});
    let counts = app.post_ok(&samples, &body, StatusCode::CREATED).await;
    assert_eq!(counts["frontal"], 1, "{counts}");
    assert_eq!(counts["from_frames"]["drawn"], 1, "{counts}");
    let negative = json!({"object": object, "label": "negative",
                          "box": {"x": 0, "y": 0, "width": 640, "height": 480}});
    let counts = app.post_ok(&samples, &negative, StatusCode::CREATED).await;
    assert_eq!(
        (counts["frontal"].as_i64(), counts["negative"].as_i64()),
        (Some(1), Some(1))
    );
    assert_eq!(counts["from_frames"]["drawn"], 2, "{counts}");
    // The stored sample is the box's pixels of the frame.
    let stored = app.state().store.samples(object).await.unwrap();
    let crop = image::load_from_memory(&stored[0].image).unwrap().to_rgb8();
    assert_eq!(crop.dimensions(), (32, 80));
    assert_eq!(crop.get_pixel(0, 0).0, [9, 100, 50]);
    assert_eq!(crop.get_pixel(31, 79).0, [9, 131, 129]);

    let refusal = |body: Value| {
        let app = &app;
        let samples = samples.clone();
        async move {
            assert_problem(
                app.post(&samples, &body).await,
                StatusCode::UNPROCESSABLE_ENTITY,
            )
            .await
        }
    };
    let detail = refusal(json!({"object": object, "label": "frontal",
                                "box": {"x": 620, "y": 50, "width": 32, "height": 80}}))
    .await;
    assert!(detail.starts_with("box: "), "{detail}");
    let detail = refusal(json!({"object": object, "label": "frontal",
                                "box": {"x": -1, "y": 0, "width": 32, "height": 80}}))
    .await;
    assert!(detail.starts_with("box: "), "{detail}");
    let detail = refusal(json!({"object": object, "label": "frontal",
                                "box": {"x": 10, "y": 10, "width": 0, "height": 80}}))
    .await;
    assert!(detail.starts_with("box.width"), "{detail}");
    let detail = refusal(json!({"object": object, "label": "frontal",
                                "box": {"x": 10, "y": 10, "width": 32, "height": -5}}))
    .await;
    assert!(detail.starts_with("box.height"), "{detail}");
    let detail = refusal(json!({"object": stranger, "label": "frontal",
                                "box": {"x": 10, "y": 10, "width": 32, "height": 80}}))
    .await;
    assert!(detail.starts_with("object: "), "{detail}");
    let detail = refusal(json!({"object": object, "label": "blurry",
                                "box": {"x": 10, "y": 10, "width": 32, "height": 80}}))
    .await;
    assert!(detail.contains("label"), "{detail}");

    let good_box = json!({"x": 10, "y": 10, "width": 32, "height": 80});
    for (path, object) in [
        (
            format!("/api/v1/cameras/999/frames/{frame}/samples"),
            object,
        ),
        (
            format!("/api/v1/cameras/{camera}/frames/12345/samples"),
            object,
        ),
        (samples.clone(), 999),
    ] {
        let body = json!({"object": object, "label": "frontal", "box": good_box});
        assert_problem(app.post(&path, &body).await, StatusCode::NOT_FOUND).await;
    }

    // Newer frames push the first one's image out: its result stays, its pixels are gone.
    for shade in 0..IMAGES_KEPT_PER_CAMERA as u8 {
        post_frame(&app, camera, flat_frame(shade), "rfid").await;
    }
    let body = json!({"object": object, "label": "frontal", "box": good_box});
    let detail = assert_problem(
        app.post(&samples, &body).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.starts_with("frame: "), "{detail}");
    let counts = app.state().store.sample_counts(object).await.unwrap();
    assert_eq!(counts.from_frames.drawn, 2, "no refusal stored anything");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_confident_fix_with_one_object_in_depth_proposes_its_crop() {
    let app = spawn_app().await;
    let config = SceneConfig::default();
    let sim = SimSite::paper(11);
    let site = paper_site(&app, &sim).await;
    let object = guitar(&app, site, EPC).await;
    let camera = create(
        &app,
        &format!("/api/v1/sites/{site}/cameras"),
        &camera_json(&config),
    )
    .await;
    let proposals = format!("/api/v1/objects/{object}/proposals");
    assert_eq!(app.get_ok(&proposals).await, json!([]));

    // The guitar, with no detector yet, stands at (2.4, 1.2) facing the camera.
    let (x, y) = (2.4, 1.2);
    hear_tag_at(&app, &sim, site, x, y).await;
    let rfid = app
        .get_ok(&format!("/api/v1/objects/{object}/location"))
        .await;
    assert!(rfid["error_m"].as_f64().unwrap() < 1.2, "{rfid}");
    let placement = GuitarPlacement {
        x,
        y,
        yaw_rad: std::f64::consts::PI,
    };
    let scene = Scene::with_guitar(&config, placement, 77).render();
    let truth = scene.truth.bbox.unwrap();
    let frame = post_frame(
        &app,
        camera,
        frame_form(&scene).text("timestamp", at(1)),
        "fused",
    )
    .await;

    let listed = app.get_ok(&proposals).await;
    assert_eq!(listed.as_array().unwrap().len(), 1, "{listed}");
    let proposal = &listed[0];
    assert_eq!(proposal["frame_id"], frame);
    assert_eq!(proposal["camera_id"], camera);
    assert_eq!(proposal["view"], "frontal", "no detector yet: frontal");
    let b = &proposal["box"];
    let rect = PixelRect::new(
        b["x"].as_i64().unwrap() as i32,
        b["y"].as_i64().unwrap() as i32,
        b["width"].as_i64().unwrap() as i32,
        b["height"].as_i64().unwrap() as i32,
    );
    assert!(
        rect.iou(&truth) >= 0.5,
        "{rect:?} vs the guitar's {truth:?}"
    );
    let image = app.get(proposal["image_url"].as_str().unwrap()).await;
    assert_eq!(image.status(), StatusCode::OK);
    assert_eq!(image.headers()["content-type"], "image/png");
    let crop = image::load_from_memory(&image.bytes().await.unwrap()).unwrap();
    assert_eq!(
        (crop.width() as i32, crop.height() as i32),
        (rect.w, rect.h)
    );

    // The same still scene a second later proposes nothing new; six seconds later it does.
    post_frame(
        &app,
        camera,
        frame_form(&scene).text("timestamp", at(2)),
        "fused",
    )
    .await;
    assert_eq!(app.get_ok(&proposals).await.as_array().unwrap().len(), 1);
    post_frame(
        &app,
        camera,
        frame_form(&scene).text("timestamp", at(8)),
        "fused",
    )
    .await;
    let listed = app.get_ok(&proposals).await;
    let ids: Vec<i64> = listed
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["id"].as_i64().unwrap())
        .collect();
    assert_eq!(ids.len(), 2, "{listed}");
    assert!(ids[0] > ids[1], "newest first: {ids:?}");

    // Accepting stores the crop as a positive, under the label given, and removes it.
    let detail = assert_problem(
        app.post(
            &format!("{proposals}/{}/accept", ids[0]),
            &json!({"label": "negative"}),
        )
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(detail.contains("label"), "{detail}");
    let counts = app
        .post_ok(
            &format!("{proposals}/{}/accept", ids[0]),
            &json!({"label": "side"}),
            StatusCode::CREATED,
        )
        .await;
    assert_eq!(
        (counts["side"].as_i64(), counts["frontal"].as_i64()),
        (Some(1), Some(0))
    );
    assert_eq!(counts["from_frames"]["proposal"], 1, "{counts}");
    // Without a body, the suggested view.
    let response = app
        .client
        .post(app.url(&format!("{proposals}/{}/accept", ids[1])))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::CREATED);
    let counts: Value = response.json().await.unwrap();
    assert_eq!(counts["frontal"], 1, "{counts}");
    assert_eq!(counts["from_frames"]["proposal"], 2, "{counts}");
    assert_eq!(app.get_ok(&proposals).await, json!([]));
    let stored = app.state().store.samples(object).await.unwrap();
    let sample = image::load_from_memory(&stored[0].image).unwrap();
    assert!(sample.width() >= 8 && sample.height() > sample.width());

    // Gone once accepted; and so for every route of a missing proposal or object.
    assert_problem(
        app.post(&format!("{proposals}/{}/accept", ids[0]), &json!({}))
            .await,
        StatusCode::NOT_FOUND,
    )
    .await;
    assert_problem(
        app.get(&format!("{proposals}/{}/image", ids[0])).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    assert_problem(
        app.delete(&format!("{proposals}/{}", ids[0])).await,
        StatusCode::NOT_FOUND,
    )
    .await;
    for path in [
        "/api/v1/objects/999/proposals".to_owned(),
        "/api/v1/objects/999/proposals/1/image".to_owned(),
    ] {
        assert_problem(app.get(&path).await, StatusCode::NOT_FOUND).await;
    }
    assert_problem(
        app.post("/api/v1/objects/999/proposals/1/accept", &json!({}))
            .await,
        StatusCode::NOT_FOUND,
    )
    .await;
    // A `null` body is the schema's "no body": the missing proposal is what answers.
    assert_problem(
        app.post("/api/v1/objects/999/proposals/1/accept", &Value::Null)
            .await,
        StatusCode::NOT_FOUND,
    )
    .await;
    assert_problem(
        app.delete("/api/v1/objects/999/proposals/1").await,
        StatusCode::NOT_FOUND,
    )
    .await;

    // Rejecting removes a proposal without a sample.
    post_frame(
        &app,
        camera,
        frame_form(&scene).text("timestamp", at(15)),
        "fused",
    )
    .await;
    let listed = app.get_ok(&proposals).await;
    let id = listed[0]["id"].as_i64().unwrap();
    assert_eq!(
        app.delete(&format!("{proposals}/{id}")).await.status(),
        StatusCode::NO_CONTENT
    );
    assert_eq!(app.get_ok(&proposals).await, json!([]));
    let counts = app.state().store.sample_counts(object).await.unwrap();
    assert_eq!((counts.frontal, counts.side), (1, 1));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_frame_of_an_object_never_heard_teaches_nothing() {
    let app = spawn_app().await;
    let config = SceneConfig::default();
    let sim = SimSite::paper(11);
    let site = paper_site(&app, &sim).await;
    let object = guitar(&app, site, EPC).await;
    let camera = create(
        &app,
        &format!("/api/v1/sites/{site}/cameras"),
        &camera_json(&config),
    )
    .await;
    let scene = Scene::with_guitar(
        &config,
        GuitarPlacement {
            x: 2.4,
            y: 1.2,
            yaw_rad: std::f64::consts::PI,
        },
        77,
    )
    .render();
    // Never heard: no RFID fix, nothing to teach from.
    post_frame(
        &app,
        camera,
        frame_form(&scene).text("timestamp", at(1)),
        "fused",
    )
    .await;
    assert_eq!(
        app.get_ok(&format!("/api/v1/objects/{object}/proposals"))
            .await,
        json!([])
    );
    let counts = app.state().store.sample_counts(object).await.unwrap();
    assert_eq!(counts, Default::default());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_the_newest_proposals_of_an_object_are_kept() {
    let app = spawn_app().await;
    let site = app.create_site("home").await;
    let object = app.create_object(site, "guitar", &[EPC]).await;
    let camera = create(
        &app,
        &format!("/api/v1/sites/{site}/cameras"),
        &camera_json(&SceneConfig::default()),
    )
    .await;
    let store = &app.state().store;
    let mut ids = Vec::new();
    for frame_id in 0..PROPOSALS_KEPT_PER_OBJECT + 5 {
        let proposal = NewProposal {
            object_id: object,
            camera_id: camera,
            frame_id,
            view: ProposedView::Side,
            rect: [0, 0, 8, 20],
            image: png(DynamicImage::ImageRgb8(RgbImage::new(8, 20))),
            captured_at: Utc::now(),
        };
        ids.push(store.add_proposal(&proposal).await.unwrap());
    }
    let listed = app
        .get_ok(&format!("/api/v1/objects/{object}/proposals"))
        .await;
    let kept: Vec<i64> = listed
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["id"].as_i64().unwrap())
        .collect();
    let newest: Vec<i64> = ids.iter().rev().take(20).copied().collect();
    assert_eq!(kept, newest);
    assert_eq!(listed[0]["view"], "side");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn frames_where_the_tag_is_heard_elsewhere_are_paced_negatives() {
    let app = spawn_app().await;
    let sim = SimSite::paper(11);
    let site = paper_site(&app, &sim).await;
    let object = guitar(&app, site, EPC).await;
    // A camera at the room's far end looking out of it: the whole room is behind it.
    let config = SceneConfig {
        camera_eye: nalgebra::Point3::new(5.4, 1.2, 1.5),
        camera_target: nalgebra::Point3::new(8.4, 1.2, 0.0),
        ..SceneConfig::default()
    };
    let camera = create(
        &app,
        &format!("/api/v1/sites/{site}/cameras"),
        &camera_json(&config),
    )
    .await;
    hear_tag_at(&app, &sim, site, 2.4, 1.2).await;

    let negatives = || async {
        app.state()
            .store
            .sample_counts(object)
            .await
            .unwrap()
            .from_frames
            .heard_elsewhere
    };
    post_frame(
        &app,
        camera,
        flat_frame(1).text("timestamp", at(1)),
        "fused",
    )
    .await;
    assert_eq!(negatives().await, 1);
    // At most one a minute.
    post_frame(
        &app,
        camera,
        flat_frame(2).text("timestamp", at(30)),
        "fused",
    )
    .await;
    assert_eq!(negatives().await, 1);
    post_frame(
        &app,
        camera,
        flat_frame(3).text("timestamp", at(62)),
        "fused",
    )
    .await;
    let counts = app.state().store.sample_counts(object).await.unwrap();
    assert_eq!(
        (counts.from_frames.heard_elsewhere, counts.negative),
        (2, 2)
    );
    // The negative is the whole frame.
    let stored = app.state().store.samples(object).await.unwrap();
    let whole = image::load_from_memory(&stored[1].image).unwrap().to_rgb8();
    assert_eq!(whole.dimensions(), (640, 480));
    assert_eq!(whole.get_pixel(0, 0).0[0], 3);
    assert!(
        app.get_ok(&format!("/api/v1/objects/{object}/proposals"))
            .await
            .as_array()
            .unwrap()
            .is_empty()
    );
}
