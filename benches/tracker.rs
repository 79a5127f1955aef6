//! The per-object tracker's update cost (target: <= 5 us per reading), on 1-second batches of
//! one tag heard by 4 readers at 25 reads/s each, still and then carried across the floor.
//!
//!     cargo bench --bench tracker
//!
//! The locator is a real WKNN over a 1k-point survey, as in the service, so the figure includes
//! the per-window locate the tracker triggers.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use tagsight::fusion::tracker::{Estimate, ObjectTracker, TagRead, TrackerParams};
use tagsight::rfid::{LocateParams, ReferencePoint, Survey, locate};

const READERS: [(f64, f64); 4] = [(0.0, 0.0), (16.0, 0.0), (0.0, 10.0), (16.0, 10.0)];
const READS_PER_READER_PER_S: i64 = 25;

fn rssi(x: f64, y: f64, reader: (f64, f64)) -> f64 {
    let d = (x - reader.0).hypot(y - reader.1).max(0.5);
    -40.0 - 22.0 * d.log10()
}

fn survey() -> Survey {
    let mut survey = Survey::new((0..READERS.len()).map(|i| format!("r{i}")).collect());
    for i in 0..1000 {
        let (x, y) = ((i % 40) as f64 * 0.4, (i / 40) as f64 * 0.4);
        let rssi_dbm = READERS.iter().map(|&r| rssi(x, y, r) as f32).collect();
        survey
            .push(ReferencePoint {
                id: i,
                x,
                y,
                z: 0.0,
                rssi_dbm,
            })
            .unwrap();
    }
    survey
}

/// One second of reads of a tag at (x, y), starting at `start_ms`.
fn batch(rng: &mut Pcg64, (x, y): (f64, f64), start_ms: i64) -> Vec<TagRead> {
    let per_s = READS_PER_READER_PER_S;
    (0..per_s * READERS.len() as i64)
        .map(|i| {
            let channel = (i % READERS.len() as i64) as usize;
            TagRead {
                channel,
                rssi_dbm: rssi(x, y, READERS[channel]) + rng.gen_range(-3.0..3.0),
                timestamp_ms: start_ms + i * 1000 / (per_s * READERS.len() as i64),
                doppler_hz: None,
            }
        })
        .collect()
}

fn tracker_benches(c: &mut Criterion) {
    let survey = survey();
    let params = LocateParams::default();
    let locator = |values: &[f64]| -> Option<Estimate> {
        let values: Vec<f32> = values.iter().map(|&v| v as f32).collect();
        let fix = locate(&survey, &values, &params).ok()?;
        Some(Estimate {
            x: fix.x,
            y: fix.y,
            z: fix.z,
            error_m: fix.error_m,
        })
    };
    let mut rng = Pcg64::seed_from_u64(5);
    // A minute still, then a walk: both regimes, replayed in a loop.
    let seconds: Vec<Vec<TagRead>> = (0..90)
        .map(|s| {
            let at = if s < 60 {
                (4.0, 3.0)
            } else {
                (4.0 + 0.3 * (s - 60) as f64, 3.0)
            };
            batch(&mut rng, at, s * 1000)
        })
        .collect();
    let reads = seconds.iter().map(Vec::len).sum::<usize>();
    let mut group = c.benchmark_group("tracker");
    group.throughput(Throughput::Elements(reads as u64));
    group.bench_function("observe_90s_4_readers", |b| {
        b.iter(|| {
            let mut tracker = ObjectTracker::new(READERS.len(), TrackerParams::default());
            for second in &seconds {
                tracker.observe(second, &locator);
            }
            black_box(tracker.location(90_000))
        })
    });
    group.finish();
}

criterion_group!(benches, tracker_benches);
criterion_main!(benches);
