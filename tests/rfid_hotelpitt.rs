//! Leave-one-out on a real survey: Anyplace's hotel floor 0 (208 positions, 206 WiFi transmitters
//! as readers), against the reference figures computed independently of tagsight
//! (the data set's README: K=1 4.08 m, K=3 plain 3.95 m, K=3 inverse distance 3.61 m).

use tagsight::rfid::{Evaluation, LocateParams, MissingReaders, Survey, Weighting, leave_one_out};

/// The radiomap's own "not heard" value (its `# NaN -110` header).
const RADIOMAP_NOT_HEARD_DBM: f64 = -110.0;

#[path = "support/hotelpitt.rs"]
mod hotelpitt;

use hotelpitt::load_floor;

/// Floor 0's survey.
fn load_survey() -> Survey {
    load_floor(0)
}

fn evaluate(
    survey: &Survey,
    k: usize,
    weighting: Weighting,
    missing: MissingReaders,
) -> Evaluation {
    let eval = leave_one_out(
        survey,
        &LocateParams {
            k,
            weighting,
            missing,
        },
    );
    println!(
        "K={k} {weighting} {missing:?}: mean {:.3} m, median {:.3} m, p90 {:.3} m, skipped {}",
        eval.mean_m, eval.p50_m, eval.p90_m, eval.skipped
    );
    eval
}

fn assert_within_5_percent(got: f64, reference: f64, what: &str) {
    assert!(
        (got - reference).abs() <= 0.05 * reference,
        "{what}: {got:.3} m vs reference {reference} m"
    );
}

#[test]
fn fill_at_the_radiomap_floor_reproduces_the_reference_figures() {
    let survey = load_survey();
    assert_eq!((survey.len(), survey.readers().len()), (208, 206));
    let fill = MissingReaders::Fill {
        rssi_dbm: RADIOMAP_NOT_HEARD_DBM,
    };
    let cases = [
        (3, Weighting::Idw, 3.61, "K=3 inverse distance"),
        (1, Weighting::Idw, 4.08, "K=1"),
        (3, Weighting::Uniform, 3.95, "K=3 plain"),
        (4, Weighting::Idw, 3.78, "K=4 inverse distance"),
    ];
    for (k, weighting, reference, what) in cases {
        let eval = evaluate(&survey, k, weighting, fill);
        assert_eq!(eval.skipped, 0);
        assert_within_5_percent(eval.mean_m, reference, what);
    }
    // The reference's median for K=3 inverse distance is 2.31 m.
    assert_within_5_percent(
        evaluate(&survey, 3, Weighting::Idw, fill).p50_m,
        2.31,
        "K=3 inverse distance median",
    );
}

#[test]
fn penalty_mode_beats_the_fill_on_the_real_survey() {
    // Comparing only shared transmitters, with the default penalty for one-sided ones, is what
    // docs/ARCHITECTURE.md asks for; on this survey it cuts the K=3 mean error by about a third
    // (3.61 m -> 2.39 m; a numpy prototype of the same rule, run when the default was chosen, gave
    // 2.390 m).
    let survey = load_survey();
    let penalty = evaluate(&survey, 3, Weighting::Idw, MissingReaders::default());
    assert_eq!(penalty.skipped, 0);
    assert!(
        (penalty.mean_m - 2.39).abs() < 0.05,
        "penalty mean {:.3} m",
        penalty.mean_m
    );
    // The paper's printed weights (farther = heavier) are worse than either.
    let paper = evaluate(&survey, 3, Weighting::Paper, MissingReaders::default());
    assert!(paper.mean_m > penalty.mean_m, "paper {:.3} m", paper.mean_m);
}

#[test]
fn the_field_model_locates_every_point_of_the_real_survey() {
    // On a WiFi walk the interpolated field trails WKNN (2.9 against 2.4 m at K=8 and K=3):
    // corridors leave little to interpolate between. `tune` chooses the method per site; this
    // holds the field to locating every point, within 1.5 times the WKNN error.
    let survey = load_survey();
    let wknn = evaluate(&survey, 3, Weighting::Idw, MissingReaders::default());
    let field = tagsight::rfid::FieldModel::fit(&survey).unwrap();
    for k in [1, 3, 5, 8] {
        for missing in [
            MissingReaders::default(),
            MissingReaders::Fill {
                rssi_dbm: RADIOMAP_NOT_HEARD_DBM,
            },
        ] {
            let params = LocateParams {
                k,
                weighting: Weighting::Idw,
                missing,
            };
            let eval = field.leave_one_out(&survey, &params);
            println!(
                "field K={k} {missing:?}: mean {:.3} m, median {:.3} m, skipped {}",
                eval.mean_m, eval.p50_m, eval.skipped
            );
            assert_eq!(eval.skipped, 0);
            if missing == MissingReaders::default() {
                assert!(eval.mean_m < 1.5 * wknn.mean_m, "{:.3} m", eval.mean_m);
            }
        }
    }
}

#[test]
fn tune_matches_or_beats_both_references_on_both_floors() {
    use tagsight::rfid::{LocateMethod, MatchSettings, tune};
    // (floor, K=3 inverse distance at the radiomap's -110 dBm: the shared data's reference)
    for (floor, fill_reference) in [(0u8, 3.61), (1, 3.62)] {
        let survey = load_floor(floor);
        let penalty = evaluate(&survey, 3, Weighting::Idw, MissingReaders::default());
        let current = MatchSettings {
            method: LocateMethod::Wknn,
            params: LocateParams::default(),
        };
        let started = std::time::Instant::now();
        let outcome = tune(std::slice::from_ref(&survey), &current).unwrap();
        println!(
            "floor {floor}: tuned {:?} mean {:.3} m (current {:.3} m, K=3 penalty {:.3} m) over {} candidates in {:.2} s",
            outcome.best,
            outcome.best_score.mean_m,
            outcome.current_score.mean_m,
            penalty.mean_m,
            outcome.candidates,
            started.elapsed().as_secs_f64()
        );
        assert_eq!(outcome.best_score.located, survey.len());
        assert!(outcome.best_score.mean_m <= penalty.mean_m + 1e-9);
        assert!(outcome.best_score.mean_m < fill_reference);
    }
}
