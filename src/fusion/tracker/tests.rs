//! The tracker on a synthetic room: three readers, log-distance RSSI with Gaussian noise, and a
//! locator that inverts the same model on a 5 cm grid (so its only error is the noise's).

use super::*;

const READERS: [(f64, f64); 3] = [(0.0, 0.0), (4.0, 0.0), (2.0, 3.0)];

fn model_rssi(reader: (f64, f64), x: f64, y: f64) -> f64 {
    let d = (reader.0 - x).hypot(reader.1 - y).max(0.1);
    -40.0 - 25.0 * d.log10()
}

/// Deterministic Gaussian noise (xorshift64* and Box-Muller).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn gaussian(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// Maximum likelihood on a 5 cm grid over the 4 x 3 m room; the error is a fixed 0.5 m.
fn locator(rssi: &[f64]) -> Option<Estimate> {
    let mut best: Option<(f64, f64, f64)> = None;
    for i in 0..=80 {
        for j in 0..=60 {
            let (x, y) = (i as f64 * 0.05, j as f64 * 0.05);
            let mut cost = 0.0;
            let mut heard = 0;
            for (r, &value) in READERS.iter().zip(rssi) {
                if value.is_finite() {
                    cost += (value - model_rssi(*r, x, y)).powi(2);
                    heard += 1;
                }
            }
            if heard > 0 && best.is_none_or(|b| cost < b.2) {
                best = Some((x, y, cost));
            }
        }
    }
    best.map(|(x, y, _)| Estimate {
        x,
        y,
        z: 0.0,
        error_m: 0.5,
    })
}

/// Reads of a tag at (x, y) over [from_ms, to_ms): each reader every 50 ms, noise of sigma dB.
fn reads(x: f64, y: f64, from_ms: i64, to_ms: i64, sigma: f64, noise: &mut Noise) -> Vec<TagRead> {
    let mut out = Vec::new();
    let mut t = from_ms;
    while t < to_ms {
        for (channel, reader) in READERS.iter().enumerate() {
            out.push(TagRead {
                channel,
                rssi_dbm: model_rssi(*reader, x, y) + sigma * noise.gaussian(),
                timestamp_ms: t + channel as i64,
                doppler_hz: None,
            });
        }
        t += 50;
    }
    out
}

fn distance(location: &TrackedLocation, x: f64, y: f64) -> f64 {
    (location.estimate.x - x).hypot(location.estimate.y - y)
}

fn tracker() -> ObjectTracker {
    ObjectTracker::new(READERS.len(), TrackerParams::default())
}

/// Streams one-second batches of a tag at (x, y), returning each second's answer.
fn stream(
    tracker: &mut ObjectTracker,
    (x, y): (f64, f64),
    seconds: std::ops::Range<i64>,
    noise: &mut Noise,
) -> Vec<TrackedLocation> {
    seconds
        .map(|s| {
            let batch = reads(x, y, s * 1000, (s + 1) * 1000, 3.0, noise);
            tracker.observe(&batch, &locator);
            tracker.location((s + 1) * 1000).expect("heard")
        })
        .collect()
}

#[test]
fn a_still_tag_settles_and_its_answer_sharpens_instead_of_jumping() {
    let mut noise = Noise(7);
    let mut tracker = tracker();
    let answers = stream(&mut tracker, (1.3, 1.1), 0..60, &mut noise);
    assert_eq!(tracker.state(), MotionState::Stationary);
    let last = answers.last().unwrap();
    assert!(distance(last, 1.3, 1.1) < 0.1, "{last:?}");
    // After settling, consecutive answers move by millimetres to centimetres, not decimetres.
    let jumps: Vec<f64> = answers[10..]
        .windows(2)
        .map(|w| distance(&w[1], w[0].estimate.x, w[0].estimate.y))
        .collect();
    assert!(jumps.iter().all(|&j| j < 0.11), "{jumps:?}");
    // One-second windows on their own wander much more.
    let mut noise = Noise(7);
    let singles: Vec<f64> = (0..60)
        .filter_map(|s| {
            let batch = reads(1.3, 1.1, s * 1000, (s + 1) * 1000, 3.0, &mut noise);
            let mut one = ObjectTracker::new(READERS.len(), TrackerParams::default());
            one.observe(&batch, &locator);
            one.location(0).map(|l| distance(&l, 1.3, 1.1))
        })
        .collect();
    let worst_single = singles.iter().copied().fold(0.0, f64::max);
    let worst_tracked = answers[10..]
        .iter()
        .map(|a| distance(a, 1.3, 1.1))
        .fold(0.0, f64::max);
    assert!(
        worst_tracked < worst_single / 2.0,
        "{worst_tracked} vs {worst_single}"
    );
}

#[test]
fn a_camera_fix_holds_while_only_rfid_is_heard() {
    let mut noise = Noise(11);
    let mut tracker = tracker();
    stream(&mut tracker, (2.5, 1.0), 0..10, &mut noise);
    // The camera sees it 0.3 m from where RFID alone puts it (RFID's bias at this spot).
    tracker.observe_vision(VisionFix {
        estimate: Estimate {
            x: 2.8,
            y: 1.2,
            z: 0.5,
            error_m: 0.1,
        },
        source: FixSource::Depth,
        probability: 0.97,
        timestamp_ms: 10_000,
    });
    let answers = stream(&mut tracker, (2.5, 1.0), 10..130, &mut noise);
    for answer in &answers {
        assert!(distance(answer, 2.8, 1.2) < 0.2, "{answer:?}");
        assert_eq!(answer.source, FixSource::Depth);
        assert_eq!(answer.state, MotionState::Stationary);
    }
    assert!(answers.last().unwrap().confidence > 0.9);
}

#[test]
fn a_camera_fix_before_the_first_reading_holds_once_the_tag_is_heard() {
    // After a restart or on a new object the camera may see it before RFID has settled.
    let mut noise = Noise(29);
    let mut tracker = tracker();
    tracker.observe_vision(VisionFix {
        estimate: Estimate {
            x: 1.1,
            y: 2.3,
            z: 0.5,
            error_m: 0.1,
        },
        source: FixSource::Rgb,
        probability: 0.9,
        timestamp_ms: 0,
    });
    let answers = stream(&mut tracker, (1.2, 2.0), 0..60, &mut noise);
    for answer in &answers {
        assert!(distance(answer, 1.1, 2.3) < 0.2, "{answer:?}");
        assert_eq!(answer.source, FixSource::Rgb);
    }
    assert_eq!(answers.last().unwrap().state, MotionState::Stationary);
    // And a real move still ends it.
    let moved = stream(&mut tracker, (3.4, 0.4), 60..70, &mut noise);
    assert!(
        distance(moved.last().unwrap(), 3.4, 0.4) < 0.6,
        "{:?}",
        moved.last()
    );
}

#[test]
fn a_move_is_followed_within_three_windows_and_then_the_tag_is_still_again() {
    let mut noise = Noise(3);
    let mut tracker = tracker();
    stream(&mut tracker, (0.8, 0.6), 0..30, &mut noise);
    let after = stream(&mut tracker, (3.2, 2.2), 30..60, &mut noise);
    let within = after
        .iter()
        .position(|a| distance(a, 3.2, 2.2) < 0.6)
        .expect("reaches the new point");
    assert!(within < 3, "took {} windows: {:?}", within + 1, &after[..4]);
    assert!(after[..4].iter().any(|a| a.state == MotionState::Moving));
    let last = after.last().unwrap();
    assert_eq!(last.state, MotionState::Stationary);
    assert!(
        last.since_ms >= 30_000 && last.since_ms <= 36_000,
        "{last:?}"
    );
    assert!(distance(last, 3.2, 2.2) < 0.15, "{last:?}");
}

#[test]
fn a_gap_in_hearing_and_a_doppler_shift_end_stillness() {
    let mut noise = Noise(5);
    let mut tracker = tracker();
    stream(&mut tracker, (1.0, 1.0), 0..20, &mut noise);
    assert_eq!(tracker.state(), MotionState::Stationary);
    stream(&mut tracker, (1.0, 1.0), 40..41, &mut noise);
    assert_eq!(tracker.state(), MotionState::Unknown, "20 s unheard");

    let mut tracker = self::tracker();
    stream(&mut tracker, (1.0, 1.0), 0..20, &mut noise);
    let mut batch = reads(1.0, 1.0, 20_000, 21_000, 3.0, &mut noise);
    batch.iter_mut().for_each(|r| r.doppler_hz = Some(-6.0));
    tracker.observe(&batch, &locator);
    tracker.observe(&reads(1.0, 1.0, 21_000, 21_100, 3.0, &mut noise), &locator);
    assert_eq!(tracker.state(), MotionState::Moving);
}

#[test]
fn a_camera_fix_far_from_a_still_track_means_it_moved() {
    let mut noise = Noise(9);
    let mut tracker = tracker();
    stream(&mut tracker, (1.0, 1.0), 0..10, &mut noise);
    let fix = |x: f64, t: i64| VisionFix {
        estimate: Estimate {
            x,
            y: 1.0,
            z: 0.5,
            error_m: 0.1,
        },
        source: FixSource::Depth,
        probability: 0.95,
        timestamp_ms: t,
    };
    tracker.observe_vision(fix(1.05, 10_000));
    assert_eq!(tracker.state(), MotionState::Stationary);
    tracker.observe_vision(fix(2.5, 11_000));
    assert_eq!(tracker.state(), MotionState::Moving);
    let location = tracker.location(11_000).unwrap();
    assert!(distance(&location, 2.5, 1.0) < 0.05, "{location:?}");
    // An unsure detection is not used at all.
    let mut unsure = fix(0.2, 12_000);
    unsure.probability = 0.2;
    tracker.observe_vision(unsure);
    assert!(distance(&tracker.location(12_000).unwrap(), 2.5, 1.0) < 0.05);
}

#[test]
fn confidence_is_a_probability_that_fades_with_age() {
    let mut noise = Noise(13);
    let mut tracker = tracker();
    let answers = stream(&mut tracker, (2.0, 1.5), 0..10, &mut noise);
    let now = answers.last().unwrap();
    assert!((0.0..=1.0).contains(&now.confidence));
    let later = tracker.location(10_000 + 600_000).unwrap();
    assert!(
        (later.confidence - now.confidence / 2.0).abs() < 1e-9,
        "{later:?}"
    );
    assert_eq!(later.timestamp_ms, now.timestamp_ms);
}
