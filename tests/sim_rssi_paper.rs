//! The simulated paper site is about as hard for WKNN as the paper's room was.
//!
//! The paper (section IV.B, table I) reports a mean error of 0.77 m for case 1 (one tag facing
//! the antennas, one survey) and 1.04 m when matching against its four surveys, one per tag
//! orientation. A small inverse-distance WKNN here (K = 4, L1 over readers, -90 dBm for "not
//! heard", as in the paper) runs leave-one-out over the reference points; the bands are wide
//! because the room is random, but a model that is far too easy or far too hard fails.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use tagsight::sim::site::{PAPER_ORIENTATIONS_DEG, mean_rssi_per_reader, survey_name};
use tagsight::sim::{ReaderLayout, SimFingerprint, SimSite};

/// The paper's default for a reader that heard nothing (section III.C.1).
const NOT_HEARD_DBM: f64 = -90.0;
const K: usize = 4;
const ROOMS: u64 = 5;

fn wknn(survey: &[&SimFingerprint], query: &[f64]) -> (f64, f64) {
    let mut by_distance: Vec<(f64, &SimFingerprint)> = survey
        .iter()
        .map(|fingerprint| {
            let distance = fingerprint
                .rssi_dbm
                .iter()
                .zip(query)
                .map(|(stored, live)| (stored.unwrap_or(NOT_HEARD_DBM) - live).abs())
                .sum::<f64>();
            (distance, *fingerprint)
        })
        .collect();
    by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
    let nearest = &by_distance[..K];
    let weights: Vec<f64> = nearest.iter().map(|(d, _)| 1.0 / (d + 1e-6)).collect();
    let total: f64 = weights.iter().sum();
    let x = nearest
        .iter()
        .zip(&weights)
        .map(|((_, f), w)| f.x * w)
        .sum::<f64>()
        / total;
    let y = nearest
        .iter()
        .zip(&weights)
        .map(|((_, f), w)| f.y * w)
        .sum::<f64>()
        / total;
    (x, y)
}

/// Mean leave-one-out error over the reference points. Queries are one second of reads on
/// `query_day`, with the orientation chosen per point by `orientation_of`; only surveys named in
/// `surveys` are matched.
fn mean_error_m(
    site: &SimSite,
    surveys: &[String],
    query_day: u32,
    orientation_of: impl Fn(usize) -> f64,
) -> f64 {
    let mut rng = Pcg64Mcg::seed_from_u64(site.seed() + 1000);
    let all = site.surveys(&mut rng);
    let today = site.on_day(query_day);
    let points = site.survey_points();
    let total: f64 = points
        .iter()
        .enumerate()
        .map(|(index, &(x, y))| {
            let reads = today.reads(
                &today.tag_at(x, y, orientation_of(index)),
                0,
                1000,
                &mut rng,
            );
            let (means, _) = mean_rssi_per_reader(&reads, site.readers().len());
            let query: Vec<f64> = means.iter().map(|m| m.unwrap_or(NOT_HEARD_DBM)).collect();
            let others: Vec<&SimFingerprint> = all
                .iter()
                .filter(|f| surveys.contains(&f.survey) && (f.x, f.y) != (x, y))
                .collect();
            let (est_x, est_y) = wknn(&others, &query);
            (est_x - x).hypot(est_y - y)
        })
        .sum();
    total / points.len() as f64
}

/// Case 1: the tag faces the antennas (270 deg, towards y = 0) in the survey and the queries.
fn case_one(site: &SimSite) -> f64 {
    mean_error_m(site, &[survey_name(270.0)], 0, |_| 270.0)
}

/// Four surveys; queries the next day in every orientation in turn.
fn four_surveys(site: &SimSite) -> f64 {
    let names: Vec<String> = PAPER_ORIENTATIONS_DEG
        .iter()
        .map(|&o| survey_name(o))
        .collect();
    mean_error_m(site, &names, 1, |index| PAPER_ORIENTATIONS_DEG[index % 4])
}

fn average_over_rooms(layout: ReaderLayout, error_of: fn(&SimSite) -> f64) -> f64 {
    (0..ROOMS)
        .map(|seed| error_of(&SimSite::with_layout(layout, seed)))
        .sum::<f64>()
        / ROOMS as f64
}

#[test]
fn paper_layout_is_about_as_hard_as_the_paper_room() {
    let case_one_m = average_over_rooms(ReaderLayout::Paper, case_one);
    let four_surveys_m = average_over_rooms(ReaderLayout::Paper, four_surveys);
    println!(
        "paper layout: case 1 mean error {case_one_m:.2} m, four surveys {four_surveys_m:.2} m"
    );
    // Paper: 0.77 m and 1.04 m.
    assert!((0.5..=1.1).contains(&case_one_m), "case 1: {case_one_m} m");
    assert!(
        (0.7..=1.4).contains(&four_surveys_m),
        "four surveys: {four_surveys_m} m"
    );
    // Orientation changes make matching harder.
    assert!(four_surveys_m > case_one_m);
}

#[test]
fn an_antenna_on_each_side_does_better_as_the_paper_suggests() {
    let paper_m = average_over_rooms(ReaderLayout::Paper, four_surveys);
    let four_sides_m = average_over_rooms(ReaderLayout::FourSides, four_surveys);
    println!("four surveys: paper layout {paper_m:.2} m, four sides {four_sides_m:.2} m");
    assert!(
        four_sides_m < paper_m,
        "four sides {four_sides_m} m, paper {paper_m} m"
    );
}
