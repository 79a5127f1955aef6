//! `tagsight demo`: the service on a fresh temporary database with a live simulated site.
//!
//! Everything reaches the server through its real HTTP API, as a deployment's readers and
//! cameras would: the site, its readers and survey, a Kinect-like camera, a guitar with a tag,
//! its training samples and detector; then a driver walks the guitar around the floor and
//! streams its tag's readings (10 Hz) and RGB-D frames (5 fps).

mod progress;

use std::io::Cursor;
use std::net::SocketAddr;
use std::time::Duration;

use image::{DynamicImage, ImageFormat, RgbImage};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use reqwest::multipart::{Form, Part};
use serde_json::{Value, json};

use crate::sim::SimSite;
use crate::sim::samples::{self, SamplePlan};
use crate::sim::scene::{GuitarPlacement, Scene, SceneConfig};
use progress::Progress;

/// The demo guitar's tag.
pub const DEMO_EPC: &str = "E2801190A5021F80055817CA";
/// Readings are posted this often (10 Hz).
pub const READINGS_PERIOD_MS: i64 = 100;
/// A frame every this many reading periods (5 fps).
pub const READINGS_PER_FRAME: i64 = 2;
/// The guitar walks a loop around the floor in this long.
pub const LAP_S: f64 = 40.0;

pub type DemoResult<T> = Result<T, Box<dyn std::error::Error + Send + Sync>>;

/// A client of the running server that fails loudly on any non-2xx answer.
struct Client {
    http: reqwest::Client,
    base: String,
}

impl Client {
    async fn post(&self, path: &str, body: &Value) -> DemoResult<Value> {
        let response = self
            .http
            .post(format!("{}{path}", self.base))
            .json(body)
            .send()
            .await?;
        Self::check(response).await
    }

    async fn post_form(&self, path: &str, form: Form) -> DemoResult<Value> {
        let response = self
            .http
            .post(format!("{}{path}", self.base))
            .multipart(form)
            .send()
            .await?;
        Self::check(response).await
    }

    async fn check(response: reqwest::Response) -> DemoResult<Value> {
        let status = response.status();
        let text = response.text().await?;
        if !status.is_success() {
            return Err(format!("the server answered {status}: {text}").into());
        }
        Ok(serde_json::from_str(&text).unwrap_or(Value::Null))
    }
}

fn png(image: DynamicImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    image
        .write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png)
        .expect("PNG encoding into memory cannot fail");
    bytes
}

/// Where the guitar stands `t_s` seconds in: an ellipse inside the floor, facing along its path.
pub fn guitar_at(config: &SceneConfig, t_s: f64) -> GuitarPlacement {
    let phase = std::f64::consts::TAU * t_s / LAP_S;
    let (cx, cy) = (config.site_width_m / 2.0, config.site_length_m / 2.0);
    let (rx, ry) = (config.site_width_m * 0.3, config.site_length_m * 0.3);
    GuitarPlacement {
        x: cx + rx * phase.cos(),
        y: cy + ry * phase.sin(),
        yaw_rad: phase + std::f64::consts::PI,
    }
}

/// The camera resource (POST …/cameras) of the simulator's Kinect.
pub fn camera_resource(config: &SceneConfig) -> Value {
    let camera = config.camera();
    let r = camera.pose.rotation;
    let t = camera.pose.translation;
    let rows: Vec<[f64; 3]> = (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect();
    json!({
        "name": "kinect", "width": camera.width, "height": camera.height,
        "intrinsics": {"fx": camera.intrinsics.fx, "fy": camera.intrinsics.fy, "cx": camera.intrinsics.cx, "cy": camera.intrinsics.cy},
        "world_to_camera": {"rotation": rows, "translation": [t.x, t.y, t.z]},
    })
}

/// The simulated room's four surveys as a fingerprint import body (POST …/fingerprints/import).
pub fn survey_resource(sim: &SimSite, seed: u64) -> Value {
    let mut rng = Pcg64::seed_from_u64(seed);
    let rows = sim
        .surveys(&mut rng)
        .iter()
        .map(|fp| {
            let rssi: serde_json::Map<String, Value> =
                sim.readers().iter().zip(&fp.rssi_dbm).map(|(r, v)| (r.name.clone(), json!(v))).collect();
            json!({"x": fp.x, "y": fp.y, "survey": fp.survey, "rssi": rssi, "samples": fp.samples.iter().sum::<u32>()})
        })
        .collect();
    Value::Array(rows)
}

/// The demo's site on the server at `base` (readers, survey, camera, the guitar) with the
/// guitar's detector trained on simulated samples: `(site, camera, object)`. Shared with the
/// frame benchmark, so that its frames are searched as the demo's are.
pub async fn seed_trained_site(
    base: &str,
    sim: &SimSite,
    config: &SceneConfig,
    seed: u64,
) -> DemoResult<(i64, i64, i64)> {
    seed_trained_site_named(base, sim, config, seed, "demo").await
}

/// [`seed_trained_site`] under another site name, for many simulated sites on one server (the
/// cluster benchmark).
pub async fn seed_trained_site_named(
    base: &str,
    sim: &SimSite,
    config: &SceneConfig,
    seed: u64,
    name: &str,
) -> DemoResult<(i64, i64, i64)> {
    let client = Client {
        http: reqwest::Client::new(),
        base: base.to_owned(),
    };
    let (site, camera, object) = seed_site(&client, sim, config, seed, name).await?;
    train(
        &client,
        config,
        object,
        seed,
        &mut Progress::new(TRAINING_STEPS),
    )
    .await?;
    Ok((site, camera, object))
}

/// The readings body of one period of the guitar's tag, read from `guitar` by `sim`'s readers.
pub fn readings_body(
    sim: &SimSite,
    guitar: &GuitarPlacement,
    at_ms: i64,
    rng: &mut Pcg64,
) -> Option<Value> {
    let tag = sim.tag_at(guitar.x, guitar.y, guitar.yaw_rad.to_degrees());
    let readings: Vec<Value> = sim
        .reads(&tag, at_ms - READINGS_PERIOD_MS, READINGS_PERIOD_MS, rng)
        .iter()
        .map(|r| {
            json!({"epc": DEMO_EPC, "reader": sim.readers()[r.reader].name, "rssi_dbm": r.rssi_dbm,
                   "timestamp": crate::tracking::millis_to_datetime(r.timestamp_ms)})
        })
        .collect();
    (!readings.is_empty()).then(|| json!({ "readings": readings }))
}

async fn seed_site(
    client: &Client,
    sim: &SimSite,
    config: &SceneConfig,
    seed: u64,
    name: &str,
) -> DemoResult<(i64, i64, i64)> {
    let site = client
        .post("/api/v1/sites", &json!({"name": name, "width_m": config.site_width_m, "length_m": config.site_length_m}))
        .await?["id"]
        .as_i64()
        .ok_or("no site id")?;
    for reader in sim.readers() {
        let [x, y, z] = reader.antenna.position_m;
        client
            .post(
                &format!("/api/v1/sites/{site}/readers"),
                &json!({"name": reader.name, "x": x, "y": y, "z": z}),
            )
            .await?;
    }
    client
        .post(
            &format!("/api/v1/sites/{site}/fingerprints/import"),
            &survey_resource(sim, seed),
        )
        .await?;
    let camera = client
        .post(
            &format!("/api/v1/sites/{site}/cameras"),
            &camera_resource(config),
        )
        .await?["id"]
        .as_i64()
        .ok_or("no camera id")?;
    let body = json!({"name": "guitar", "tags": [DEMO_EPC], "width_m": 0.4, "height_m": 1.0});
    let object = client
        .post(&format!("/api/v1/sites/{site}/objects"), &body)
        .await?["id"]
        .as_i64()
        .ok_or("no object id")?;
    Ok((site, camera, object))
}

/// Steps of [`train`], for its progress.
const TRAINING_STEPS: u64 = 5;

async fn train(
    client: &Client,
    config: &SceneConfig,
    object: i64,
    seed: u64,
    progress: &mut Progress,
) -> DemoResult<()> {
    let config = config.clone();
    progress.step("rendering training samples");
    let sets = tokio::task::spawn_blocking(move || {
        samples::generate(&config, &SamplePlan::default(), seed)
    })
    .await??;
    for (label, images) in [
        ("frontal", &sets.frontal),
        ("side", &sets.side),
        ("negative", &sets.negatives),
    ] {
        progress.step(&format!("uploading {} {label} samples", images.len()));
        let mut form = Form::new().text("label", label);
        for (i, image) in images.iter().enumerate() {
            let bytes = png(DynamicImage::ImageRgb8(image.clone()));
            form = form.part(
                "image",
                Part::bytes(bytes).file_name(format!("{label}-{i}.png")),
            );
        }
        client
            .post_form(&format!("/api/v1/objects/{object}/samples"), form)
            .await?;
    }
    progress.step("training the guitar detector");
    let summary = client
        .post(
            &format!("/api/v1/objects/{object}/detector/train"),
            &json!({}),
        )
        .await?;
    progress.finish(&format!(
        "trained the guitar detector: frontal {:.1}%, side {:.1}% on its training set",
        summary["views"]["frontal"]["train_accuracy"]
            .as_f64()
            .unwrap_or(0.0)
            * 100.0,
        summary["views"]["side"]["train_accuracy"]
            .as_f64()
            .unwrap_or(0.0)
            * 100.0
    ));
    Ok(())
}

fn frame_form(rgb: RgbImage, depth: crate::sim::scene::DepthImage, at_ms: i64) -> Form {
    let timestamp = crate::tracking::millis_to_datetime(at_ms).to_rfc3339();
    Form::new()
        .part(
            "rgb",
            Part::bytes(png(DynamicImage::ImageRgb8(rgb))).file_name("rgb.png"),
        )
        .part(
            "depth",
            Part::bytes(png(DynamicImage::ImageLuma16(depth))).file_name("depth.png"),
        )
        .text("timestamp", timestamp)
}

/// Moves the guitar and streams its readings and frames until `stop` resolves.
async fn drive(
    client: &Client,
    sim: &SimSite,
    config: &SceneConfig,
    site: i64,
    camera: i64,
    seed: u64,
) -> DemoResult<()> {
    let mut rng = Pcg64::seed_from_u64(seed ^ 0xd1e0);
    let started = tokio::time::Instant::now();
    let epoch_ms = chrono::Utc::now().timestamp_millis();
    let mut ticker = tokio::time::interval(Duration::from_millis(READINGS_PERIOD_MS as u64));
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut frame_in_flight: Option<tokio::task::JoinHandle<DemoResult<()>>> = None;
    for tick in 0i64.. {
        ticker.tick().await;
        let t_s = started.elapsed().as_secs_f64();
        let at_ms = epoch_ms + (t_s * 1000.0) as i64;
        let guitar = guitar_at(config, t_s);
        if let Some(body) = readings_body(sim, &guitar, at_ms, &mut rng) {
            client
                .post(&format!("/api/v1/sites/{site}/readings"), &body)
                .await?;
        }
        let frame_due = tick % READINGS_PER_FRAME == 0;
        if frame_due
            && frame_in_flight
                .as_ref()
                .is_none_or(|task| task.is_finished())
        {
            if let Some(task) = frame_in_flight.take() {
                task.await??;
            }
            let (config, http, base) = (config.clone(), client.http.clone(), client.base.clone());
            let scene_seed = seed.wrapping_add(tick as u64 / 50);
            frame_in_flight = Some(tokio::spawn(async move {
                let form = tokio::task::spawn_blocking(move || {
                    let frame = Scene::with_guitar(&config, guitar, scene_seed).render();
                    frame_form(frame.rgb, frame.depth, at_ms)
                })
                .await?;
                let client = Client { http, base };
                match client
                    .post_form(&format!("/api/v1/cameras/{camera}/frames"), form)
                    .await
                {
                    // A busy server sheds frames with 503: skip this one, as a camera would.
                    Err(error) if error.to_string().contains("503") => Ok(()),
                    other => other.map(drop),
                }
            }));
        }
    }
    Ok(())
}

/// Runs the demo until SIGINT or SIGTERM.
pub async fn run(bind: SocketAddr, seed: u64) -> DemoResult<()> {
    let dir = tempfile::tempdir()?;
    let listener = crate::app::bind(bind).await?;
    let server = crate::app::spawn(listener, &dir.path().join("demo.db").into()).await?;
    let base = format!("http://{}", server.addr);
    println!("tagsight listening on {base}");
    let client = Client {
        http: reqwest::Client::new(),
        base: base.clone(),
    };
    let config = SceneConfig::default();
    let sim = SimSite::paper(seed);
    let (site, camera, object) = seed_site(&client, &sim, &config, seed, "demo").await?;
    println!(
        "seeded site {site}: {} readers, camera {camera}, object {object} (guitar); training its detector…",
        sim.readers().len()
    );
    let mut progress = Progress::new(TRAINING_STEPS);
    train(&client, &config, object, seed, &mut progress).await?;
    let signal = crate::app::shutdown_signal();
    println!("live: dashboard {base}/?site={site}, survey {base}/survey?site={site}; Ctrl-C stops");
    tokio::select! {
        result = drive(&client, &sim, &config, site, camera, seed) => result?,
        () = signal => {},
    }
    server.stop().await?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_guitar_stays_on_the_floor() {
        let config = SceneConfig::default();
        for step in 0..400 {
            let g = guitar_at(&config, step as f64 * 0.1);
            assert!(
                (0.0..=config.site_width_m).contains(&g.x)
                    && (0.0..=config.site_length_m).contains(&g.y),
                "{g:?}"
            );
        }
    }
}
