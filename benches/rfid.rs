//! locate() at the sizes docs/ARCHITECTURE.md sets targets for (1k fingerprints x 4 readers:
//! p50 <= 50 us; 20k x 520: p50 <= 2 ms, one thread), the field model's locate (1k x 4:
//! <= 200 us), `tune` (576 points x 121 transmitters: <= 10 s), plus reading-window ingestion.
//!
//!     cargo bench --bench rfid
//!
//! Surveys are synthetic: log-distance path loss with uniform +-3 dB shadowing, reference points
//! on a regular grid, queries at random floor positions. `tune` also runs on a real WiFi survey,
//! Anyplace's HOTELPITT floor 0.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use tagsight::rfid::{
    FieldModel, LocateMethod, LocateParams, MatchSettings, MissingReaders, ReadingWindows,
    ReferencePoint, Survey, leave_one_out, locate, tune,
};

#[path = "../tests/support/hotelpitt.rs"]
mod hotelpitt;

struct Site {
    width_m: f64,
    length_m: f64,
    readers: Vec<(f64, f64)>,
    /// Path-loss exponent: 2-ish in the open, ~4 through hotel walls.
    exponent: f64,
    sensitivity_dbm: f64,
}

impl Site {
    fn rssi(&self, rng: &mut Pcg64, x: f64, y: f64) -> Vec<f32> {
        self.readers
            .iter()
            .map(|&(rx, ry)| {
                let d = (x - rx).hypot(y - ry).max(0.5);
                let rssi = -40.0 - 10.0 * self.exponent * d.log10() + rng.gen_range(-3.0..3.0);
                if rssi < self.sensitivity_dbm {
                    f32::NAN
                } else {
                    rssi as f32
                }
            })
            .collect()
    }

    fn survey(&self, rng: &mut Pcg64, columns: usize, rows: usize) -> Survey {
        let mut survey = Survey::new(
            (0..self.readers.len())
                .map(|i| format!("reader-{i}"))
                .collect(),
        );
        for i in 0..columns * rows {
            let x = (i % columns) as f64 * self.width_m / columns as f64;
            let y = (i / columns) as f64 * self.length_m / rows as f64;
            let rssi_dbm = self.rssi(rng, x, y);
            survey
                .push(ReferencePoint {
                    id: i as i64,
                    x,
                    y,
                    z: 0.0,
                    rssi_dbm,
                })
                .unwrap();
        }
        survey
    }

    fn queries(&self, rng: &mut Pcg64, n: usize) -> Vec<Vec<f32>> {
        (0..n)
            .map(|_| {
                let (x, y) = (
                    rng.gen_range(0.0..self.width_m),
                    rng.gen_range(0.0..self.length_m),
                );
                self.rssi(rng, x, y)
            })
            .collect()
    }
}

/// Readers on a regular grid over the floor.
fn reader_grid(columns: usize, rows: usize, width_m: f64, length_m: f64) -> Vec<(f64, f64)> {
    (0..columns * rows)
        .map(|i| {
            (
                ((i % columns) as f64 + 0.5) * width_m / columns as f64,
                ((i / columns) as f64 + 0.5) * length_m / rows as f64,
            )
        })
        .collect()
}

fn bench_locate(
    c: &mut Criterion,
    name: &str,
    site: &Site,
    grid: (usize, usize),
    params: LocateParams,
) {
    let mut rng = Pcg64::seed_from_u64(7);
    let survey = site.survey(&mut rng, grid.0, grid.1);
    let queries = site.queries(&mut rng, 64);
    let heard = survey
        .points()
        .iter()
        .map(|p| p.rssi_dbm.iter().filter(|v| !v.is_nan()).count())
        .sum::<usize>();
    println!(
        "{name}: {} points x {} readers, {:.1} heard per point",
        survey.len(),
        survey.readers().len(),
        heard as f64 / survey.len() as f64
    );
    let mut next = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            next = (next + 1) % queries.len();
            black_box(locate(&survey, &queries[next], &params).ok())
        })
    });
}

fn locate_benches(c: &mut Criterion) {
    let penalty = LocateParams::default();
    let fill = LocateParams {
        missing: MissingReaders::Fill { rssi_dbm: -90.0 },
        ..penalty
    };

    // An RFID site: 4 antennas at the corners of 16 x 10 m, every point hears all four.
    let rfid = Site {
        width_m: 16.0,
        length_m: 10.0,
        readers: vec![(0.0, 0.0), (16.0, 0.0), (0.0, 10.0), (16.0, 10.0)],
        exponent: 2.2,
        sensitivity_dbm: -100.0,
    };
    bench_locate(c, "locate/1k_x_4/penalty", &rfid, (40, 25), penalty);
    bench_locate(c, "locate/1k_x_4/fill", &rfid, (40, 25), fill);

    // A WiFi-scale site (UJIIndoorLoc's size): 520 transmitters over 200 x 100 m behind walls,
    // a few dozen heard at each point.
    let wifi = Site {
        width_m: 200.0,
        length_m: 100.0,
        readers: reader_grid(26, 20, 200.0, 100.0),
        exponent: 4.0,
        sensitivity_dbm: -90.0,
    };
    bench_locate(c, "locate/20k_x_520/penalty", &wifi, (200, 100), penalty);
    bench_locate(c, "locate/20k_x_520/fill", &wifi, (200, 100), fill);

    // Worst case: every point hears all 520 readers (no sparsity to exploit).
    let open = Site {
        exponent: 1.0,
        sensitivity_dbm: -200.0,
        ..wifi
    };
    bench_locate(
        c,
        "locate/20k_x_520_all_heard/penalty",
        &open,
        (200, 100),
        penalty,
    );

    bench_locate(
        c,
        "locate/20k_x_520_all_heard/fill",
        &open,
        (200, 100),
        fill,
    );
}

fn field_benches(c: &mut Criterion) {
    let mut rng = Pcg64::seed_from_u64(13);
    let rfid = Site {
        width_m: 16.0,
        length_m: 10.0,
        readers: vec![(0.0, 0.0), (16.0, 0.0), (0.0, 10.0), (16.0, 10.0)],
        exponent: 2.2,
        sensitivity_dbm: -100.0,
    };
    let survey = rfid.survey(&mut rng, 40, 25);
    let queries = rfid.queries(&mut rng, 64);
    let model = FieldModel::fit(&survey).expect("a survey to fit");
    let params = LocateParams::default();
    let mut next = 0;
    c.bench_function("field/locate/1k_x_4", |b| {
        b.iter(|| {
            next = (next + 1) % queries.len();
            black_box(model.locate(&queries[next], &params).ok())
        })
    });
    c.bench_function("field/fit/1k_x_4", |b| {
        b.iter(|| black_box(FieldModel::fit(&survey).ok()))
    });
}

fn evaluation_benches(c: &mut Criterion) {
    let mut rng = Pcg64::seed_from_u64(11);
    let rfid = Site {
        width_m: 16.0,
        length_m: 10.0,
        readers: vec![(0.0, 0.0), (16.0, 0.0), (0.0, 10.0), (16.0, 10.0)],
        exponent: 2.2,
        sensitivity_dbm: -100.0,
    };
    let survey = rfid.survey(&mut rng, 40, 25);
    c.bench_function("leave_one_out/1k_x_4", |b| {
        b.iter(|| black_box(leave_one_out(&survey, &LocateParams::default())))
    });
}

fn tune_benches(c: &mut Criterion) {
    // The size of the WiFi survey the defaults were found wanting on: 576 points x 121 access
    // points over a 60 x 40 m floor, most of them out of range at any one point.
    let mut rng = Pcg64::seed_from_u64(17);
    let wifi = Site {
        width_m: 60.0,
        length_m: 40.0,
        readers: reader_grid(11, 11, 60.0, 40.0),
        exponent: 3.5,
        sensitivity_dbm: -95.0,
    };
    let synthetic = wifi.survey(&mut rng, 24, 24);
    let real = hotelpitt::load_floor(0);
    let current = MatchSettings {
        method: LocateMethod::Wknn,
        params: LocateParams::default(),
    };
    let mut group = c.benchmark_group("tune");
    group.sample_size(10);
    for (name, survey) in [("576_x_121", &synthetic), ("hotelpitt_floor0", &real)] {
        let outcome = tune(std::slice::from_ref(survey), &current).expect("a survey to tune");
        println!(
            "tune/{name}: {} points x {} readers, {} candidates, best {:?} at {:.2} m (current {:.2} m)",
            survey.len(),
            survey.readers().len(),
            outcome.candidates,
            outcome.best,
            outcome.best_score.mean_m,
            outcome.current_score.mean_m
        );
        group.bench_function(name, |b| {
            b.iter(|| black_box(tune(std::slice::from_ref(survey), &current).ok()))
        });
    }
    group.finish();
}

fn window_benches(c: &mut Criterion) {
    // One ingestion batch: 500 readings of 50 tags by 4 readers, timestamps advancing 2 ms.
    let epcs: Vec<String> = (0..50).map(|i| format!("3008{i:020x}")).collect();
    let mut windows = ReadingWindows::new(1000);
    let mut t = 0i64;
    c.bench_function("windows/push_500", |b| {
        b.iter(|| {
            for i in 0..500 {
                t += 2;
                windows.push(&epcs[i % 50], i % 4, -60.0 - (i % 7) as f64, t);
            }
        })
    });
    c.bench_function("windows/mean_rssi", |b| {
        b.iter(|| black_box(windows.mean_rssi(&epcs[7], 4)))
    });
}

criterion_group!(
    benches,
    locate_benches,
    field_benches,
    evaluation_benches,
    tune_benches,
    window_benches
);
criterion_main!(benches);
