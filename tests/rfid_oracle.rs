//! tagsight's WKNN against scikit-learn's KNeighborsRegressor (tests/fixtures/wknn/generate.py).

use serde::Deserialize;
use tagsight::rfid::{LocateParams, MissingReaders, ReferencePoint, Survey, Weighting, locate};

#[derive(Deserialize)]
struct Fixture {
    scikit_learn: String,
    fill_rssi_dbm: f64,
    penalty_db: f64,
    min_shared: usize,
    readers: Vec<String>,
    survey: Vec<Point>,
    queries: Vec<Query>,
}

#[derive(Deserialize)]
struct Point {
    id: i64,
    x: f64,
    y: f64,
    rssi_dbm: Vec<Option<f32>>,
}

#[derive(Deserialize)]
struct Query {
    rssi_dbm: Vec<Option<f32>>,
    expected: Vec<Expected>,
}

#[derive(Deserialize)]
struct Expected {
    mode: String,
    k: usize,
    weighting: Weighting,
    x: f64,
    y: f64,
}

fn dense(rssi: &[Option<f32>]) -> Vec<f32> {
    rssi.iter().map(|v| v.unwrap_or(f32::NAN)).collect()
}

#[test]
fn wknn_matches_scikit_learn() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/wknn/wknn.json"
    ))
    .unwrap();
    let fixture: Fixture = serde_json::from_str(&text).unwrap();
    let mut survey = Survey::new(fixture.readers.clone());
    for p in &fixture.survey {
        survey
            .push(ReferencePoint {
                id: p.id,
                x: p.x,
                y: p.y,
                z: 0.0,
                rssi_dbm: dense(&p.rssi_dbm),
            })
            .unwrap();
    }
    let mut compared = 0;
    for (q, query) in fixture.queries.iter().enumerate() {
        for expected in &query.expected {
            let missing = match expected.mode.as_str() {
                "fill" => MissingReaders::Fill {
                    rssi_dbm: fixture.fill_rssi_dbm,
                },
                "penalty" => MissingReaders::Penalty {
                    penalty_db: fixture.penalty_db,
                    min_shared: fixture.min_shared,
                },
                other => panic!("unknown mode {other}"),
            };
            let params = LocateParams {
                k: expected.k,
                weighting: expected.weighting,
                missing,
            };
            let fix = locate(&survey, &dense(&query.rssi_dbm), &params).unwrap();
            let (dx, dy) = (fix.x - expected.x, fix.y - expected.y);
            assert!(
                dx.abs() <= 1e-6 && dy.abs() <= 1e-6,
                "query {q} {params:?}: tagsight ({}, {}) vs scikit-learn {} ({}, {})",
                fix.x,
                fix.y,
                fixture.scikit_learn,
                expected.x,
                expected.y
            );
            compared += 1;
        }
    }
    // 12 queries x 2 modes x 3 k x 3 weightings.
    assert_eq!(compared, 216);
}
