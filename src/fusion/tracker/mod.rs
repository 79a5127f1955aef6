//! One object's track over time: still, moving or unknown, from its tag's RSSI and from camera
//! fixes, on the readings' own timestamps (so a replayed session behaves as a live one).
//!
//! - **Still**, the tracker pools every read of the still period, so the RFID fix sharpens with
//!   time instead of jumping from window to window, and a camera fix, once seen, holds: a coarse
//!   RFID fix that agrees with it, or that merely contradicts it without any sign of motion, does
//!   not replace it (RFID's bias at a spot is not motion).
//! - **Leaving stillness** takes evidence of motion: the RSSI of a window shifted beyond noise
//!   ([`change`]), a Doppler shift, a gap in hearing the tag, or a camera fix far from the track.
//! - **Moving**, a constant-velocity Kalman filter ([`kalman`]) with a walking-speed bound
//!   smooths the per-window fixes and takes camera fixes as precise measurements; once the RSSI
//!   has been quiet for a few windows the object is still again.

pub mod change;
pub mod kalman;

use serde::{Deserialize, Serialize};

use super::location_state::FixSource;
use change::{ChangeTest, Moments};
use kalman::FloorKalman;

/// What the tracker believes the object is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionState {
    /// Not heard long enough to tell, or not heard for a while.
    Unknown,
    Stationary,
    Moving,
}

impl MotionState {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Unknown => "unknown",
            Self::Stationary => "stationary",
            Self::Moving => "moving",
        }
    }
}

/// The tracker's knobs. Each default says where it comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackerParams {
    /// Length of one RSSI window, ms: the site's locate window (1 s in the paper).
    pub window_ms: i64,
    /// RMS shift of the per-reader mean RSSI, dB, that counts as motion. A metre's move changes
    /// a reader's RSSI by 3 to 10 dB under the log-distance model with path-loss exponent 2 to
    /// 3 at 1 to 4 m; 4 dB sits above the 2 dB a still tag's window mean wanders. `tune`
    /// searches it.
    pub change_db: f64,
    /// The shift must also be this many standard errors (mean z over the shared readers).
    pub min_z: f64,
    /// Per-read RSSI noise is taken as at least this, dB (frequency hopping spreads a still
    /// tag's reads; readers quantise to 0.5 dB).
    pub sigma_floor_db: f64,
    /// Quiet windows in a row before a moving object counts as still: two, so one lucky window
    /// of a slow carry does not stop the track.
    pub settle_windows: u32,
    /// Not hearing the tag this long ends stillness, ms: it may have been carried out of range.
    pub gap_ms: i64,
    /// Median |Doppler| of a window above this means motion, Hz. A tag moving radially at v
    /// shifts the backscatter by 2v/λ, and λ is 0.33 m at 915 MHz: 3 Hz is 0.5 m/s, a slow walk.
    pub doppler_hz: f64,
    /// A camera fix farther than this from a still track means the object was moved, m: five
    /// times a depth fix's typical 0.1 m error.
    pub vision_gate_m: f64,
    /// Camera fixes below this detection probability are not used.
    pub min_vision_probability: f64,
    /// The carrier's top speed, m/s: brisk walking is 1.4 to 1.5 m/s (Bohannon 1997, comfortable
    /// gait speed of adults, 1.27 to 1.46 m/s).
    pub max_speed_mps: f64,
    /// White-acceleration density of a carried object, m/s²: a walker starts and stops within a
    /// second or two.
    pub accel_mps2: f64,
    /// Time over which an answer's confidence halves without new evidence, ms: things in a home
    /// stay put for minutes to hours; ten minutes keeps an hour-old answer below 2%.
    pub stale_half_life_ms: i64,
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self {
            window_ms: 1_000,
            change_db: 4.0,
            min_z: 3.0,
            sigma_floor_db: 2.0,
            settle_windows: 2,
            gap_ms: 10_000,
            doppler_hz: 3.0,
            vision_gate_m: 0.5,
            min_vision_probability: 0.5,
            max_speed_mps: 1.5,
            accel_mps2: 1.0,
            stale_half_life_ms: 600_000,
        }
    }
}

impl TrackerParams {
    fn change_test(&self) -> ChangeTest {
        ChangeTest {
            change_db: self.change_db,
            min_z: self.min_z,
            sigma_floor_db: self.sigma_floor_db,
            min_reads: 3,
        }
    }
}

/// One read of one of the object's tags. `channel` indexes (tag, reader) pairs: the caller lays
/// them out as `tag_index * readers + reader`, and the locator reads the same layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TagRead {
    pub channel: usize,
    pub rssi_dbm: f64,
    pub timestamp_ms: i64,
    pub doppler_hz: Option<f64>,
}

/// A floor estimate, world metres; `error_m` is the radius that holds the object with
/// probability [`ERROR_COVERAGE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub error_m: f64,
}

/// The probability that the object lies within `error_m` of an answer.
pub const ERROR_COVERAGE: f64 = 0.68;

/// A camera's fix of the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisionFix {
    pub estimate: Estimate,
    pub source: FixSource,
    /// The detector's calibrated probability that the window holds the object.
    pub probability: f64,
    pub timestamp_ms: i64,
}

/// The tracker's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedLocation {
    pub estimate: Estimate,
    pub source: FixSource,
    pub state: MotionState,
    /// When the current state began: for a still object, when it last stopped.
    pub since_ms: i64,
    /// The newest evidence the answer rests on.
    pub timestamp_ms: i64,
    /// The probability that the object is within [`CONFIDENCE_RADIUS_M`] of the answer.
    pub confidence: f64,
}

/// The radius that `confidence` speaks of: a metre is what a person reaching out can search.
pub const CONFIDENCE_RADIUS_M: f64 = 1.0;

/// Finds an RSSI vector (per channel, NaN = not heard) on the floor.
pub trait Locator {
    fn locate(&self, rssi_dbm: &[f64]) -> Option<Estimate>;
}

impl<F: Fn(&[f64]) -> Option<Estimate>> Locator for F {
    fn locate(&self, rssi_dbm: &[f64]) -> Option<Estimate> {
        self(rssi_dbm)
    }
}

#[derive(Debug, Clone)]
struct OpenWindow {
    start_ms: i64,
    moments: Vec<Moments>,
    doppler_abs: Vec<f64>,
}

/// A precise fix a still object keeps until it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Anchor {
    x: f64,
    y: f64,
    z: f64,
    /// Variance per axis, m².
    variance: f64,
    source: FixSource,
    probability: f64,
    timestamp_ms: i64,
}

/// Radius holding a 2-D isotropic Gaussian's mass with probability `ERROR_COVERAGE`, per unit of
/// its per-axis standard deviation: sqrt(-2 ln(1 - p)) (the Rayleigh quantile).
fn coverage_radius_per_sigma() -> f64 {
    (-2.0 * (1.0 - ERROR_COVERAGE).ln()).sqrt()
}

fn sigma_of(error_m: f64) -> f64 {
    error_m / coverage_radius_per_sigma()
}

#[derive(Debug, Clone)]
pub struct ObjectTracker {
    params: TrackerParams,
    channels: usize,
    state: MotionState,
    since_ms: i64,
    window: Option<OpenWindow>,
    /// Still: every read of the still period (closed windows).
    still: Vec<Moments>,
    /// Moving or unknown: the last closed window, and the quiet windows pooled so far.
    previous: Option<Vec<Moments>>,
    settling: Vec<Moments>,
    quiet_windows: u32,
    settle_start_ms: i64,
    kalman: Option<FloorKalman>,
    anchor: Option<Anchor>,
    last_vision: Option<VisionFix>,
    rfid: Option<Estimate>,
    last_heard_ms: Option<i64>,
}

impl ObjectTracker {
    pub fn new(channels: usize, params: TrackerParams) -> Self {
        Self {
            params,
            channels,
            state: MotionState::Unknown,
            since_ms: i64::MIN,
            window: None,
            still: vec![Moments::default(); channels],
            previous: None,
            settling: vec![Moments::default(); channels],
            quiet_windows: 0,
            settle_start_ms: i64::MIN,
            kalman: None,
            anchor: None,
            last_vision: None,
            rfid: None,
            last_heard_ms: None,
        }
    }

    pub fn state(&self) -> MotionState {
        self.state
    }

    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// When a read of the object was last heard, ms.
    pub fn last_heard_ms(&self) -> Option<i64> {
        self.last_heard_ms
    }

    /// The RFID estimate of the moment (a still object's pooled reads, else the open window):
    /// where a camera should look, whatever the answer's source.
    pub fn rfid_estimate(&self) -> Option<Estimate> {
        self.rfid
    }

    /// Folds in a batch of reads (any order within a window) and refreshes the RFID estimate.
    /// Returns how many reads were used: a moving track drops reads older than its window, and
    /// reads on unknown channels or without a finite RSSI are dropped.
    pub fn observe(&mut self, reads: &[TagRead], locator: &impl Locator) -> usize {
        let used = reads
            .iter()
            .filter(|read| self.observe_one(read, locator))
            .count();
        self.refresh_rfid(locator);
        used
    }

    fn observe_one(&mut self, read: &TagRead, locator: &impl Locator) -> bool {
        if read.channel >= self.channels || !read.rssi_dbm.is_finite() {
            return false;
        }
        let gap = self
            .last_heard_ms
            .is_some_and(|heard| read.timestamp_ms - heard > self.params.gap_ms);
        if gap {
            self.lose_track(read.timestamp_ms);
        }
        let window_ms = self.params.window_ms.max(1);
        let start_ms = match &self.window {
            Some(window) => window.start_ms,
            None => {
                self.window = Some(self.open_window(read.timestamp_ms));
                read.timestamp_ms
            }
        };
        if read.timestamp_ms < start_ms {
            // Late for its window: still tags keep it, a moving track has moved on.
            if self.state == MotionState::Stationary {
                self.still[read.channel].push(read.rssi_dbm);
                return true;
            }
            return false;
        }
        if read.timestamp_ms >= start_ms + window_ms {
            self.close_window(locator);
            let skipped = (read.timestamp_ms - start_ms) / window_ms;
            self.window = Some(self.open_window(start_ms + skipped * window_ms));
        }
        let window = self.window.as_mut().expect("a window is open");
        window.moments[read.channel].push(read.rssi_dbm);
        if let Some(doppler) = read.doppler_hz.filter(|d| d.is_finite()) {
            window.doppler_abs.push(doppler.abs());
        }
        self.last_heard_ms = Some(
            self.last_heard_ms
                .map_or(read.timestamp_ms, |t| t.max(read.timestamp_ms)),
        );
        true
    }

    fn open_window(&self, start_ms: i64) -> OpenWindow {
        OpenWindow {
            start_ms,
            moments: vec![Moments::default(); self.channels],
            doppler_abs: Vec::new(),
        }
    }

    /// Not heard for longer than the gap: what we knew may no longer hold.
    fn lose_track(&mut self, at_ms: i64) {
        self.state = MotionState::Unknown;
        self.since_ms = at_ms;
        self.window = None;
        self.previous = None;
        self.quiet_windows = 0;
        self.anchor = None;
        self.kalman = None;
        self.still.iter_mut().for_each(|m| *m = Moments::default());
    }

    fn doppler_says_moving(&self, window: &OpenWindow) -> bool {
        const MIN_DOPPLER_READS: usize = 3;
        if window.doppler_abs.len() < MIN_DOPPLER_READS {
            return false;
        }
        let mut values = window.doppler_abs.clone();
        values.sort_by(f64::total_cmp);
        values[values.len() / 2] > self.params.doppler_hz
    }

    fn close_window(&mut self, locator: &impl Locator) {
        let Some(window) = self.window.take() else {
            return;
        };
        let test = self.params.change_test();
        let doppler = self.doppler_says_moving(&window);
        let end_ms = window.start_ms + self.params.window_ms;
        match self.state {
            MotionState::Stationary => {
                let shift = test.shift(&self.still, &window.moments);
                if doppler || test.moved(&shift) {
                    self.start_moving(window.start_ms);
                    self.track_window(&window, end_ms, locator);
                } else {
                    for (still, w) in self.still.iter_mut().zip(&window.moments) {
                        still.merge(w);
                    }
                }
            }
            MotionState::Moving | MotionState::Unknown => {
                self.track_window(&window, end_ms, locator);
                let moved = self
                    .previous
                    .as_ref()
                    .is_some_and(|previous| test.moved(&test.shift(previous, &window.moments)));
                let quiet = !doppler && self.previous.is_some() && !moved;
                if (doppler || moved) && self.anchor.is_some() {
                    // A camera fix taken before the track settled holds until the tag moves.
                    self.start_moving(window.start_ms);
                    self.track_window(&window, end_ms, locator);
                    self.previous = Some(window.moments);
                    return;
                }
                if quiet {
                    if self.quiet_windows == 0 {
                        let previous = self.previous.as_ref().expect("quiet needs a previous");
                        self.settling.clone_from(previous);
                        self.settle_start_ms = window.start_ms - self.params.window_ms;
                    }
                    for (s, w) in self.settling.iter_mut().zip(&window.moments) {
                        s.merge(w);
                    }
                    self.quiet_windows += 1;
                    if self.quiet_windows >= self.params.settle_windows.max(1) {
                        self.settle();
                    }
                } else {
                    self.quiet_windows = 0;
                }
                self.previous = Some(window.moments);
            }
        }
    }

    fn start_moving(&mut self, at_ms: i64) {
        let start = self.current_estimate();
        self.state = MotionState::Moving;
        self.since_ms = at_ms;
        self.anchor = None;
        self.quiet_windows = 0;
        self.previous = None;
        self.still.iter_mut().for_each(|m| *m = Moments::default());
        self.kalman = start.map(|e| {
            FloorKalman::new(
                e.x,
                e.y,
                sigma_of(e.error_m),
                self.params.max_speed_mps,
                at_ms,
            )
        });
    }

    /// Quiet long enough: still from the start of the quiet windows, with their reads pooled.
    fn settle(&mut self) {
        self.state = MotionState::Stationary;
        self.since_ms = self.settle_start_ms;
        std::mem::swap(&mut self.still, &mut self.settling);
        self.settling
            .iter_mut()
            .for_each(|m| *m = Moments::default());
        self.quiet_windows = 0;
        self.previous = None;
        self.kalman = None;
        // A fix held since the unknown period began, else one seen while settling.
        self.anchor = self.anchor.or_else(|| {
            self.last_vision
                .filter(|v| v.timestamp_ms >= self.settle_start_ms)
                .map(anchor_of)
        });
    }

    /// A moving track's per-window fix.
    fn track_window(&mut self, window: &OpenWindow, end_ms: i64, locator: &impl Locator) {
        let Some(fix) = locator.locate(&means(&window.moments)) else {
            return;
        };
        let params = self.params;
        let kalman = self.kalman.get_or_insert_with(|| {
            FloorKalman::new(
                fix.x,
                fix.y,
                sigma_of(fix.error_m),
                params.max_speed_mps,
                end_ms,
            )
        });
        kalman.predict(end_ms, params.accel_mps2, params.max_speed_mps);
        kalman.update(fix.x, fix.y, sigma_of(fix.error_m));
    }

    /// The RFID estimate of the moment: a still object's pooled reads, else the open window.
    fn refresh_rfid(&mut self, locator: &impl Locator) {
        let mut pooled = if self.state == MotionState::Stationary {
            self.still.clone()
        } else {
            vec![Moments::default(); self.channels]
        };
        if let Some(window) = &self.window {
            for (p, w) in pooled.iter_mut().zip(&window.moments) {
                p.merge(w);
            }
        }
        if let Some(estimate) = locator.locate(&means(&pooled)) {
            self.rfid = Some(estimate);
        }
    }

    /// Folds in a camera fix; a confident one far from a still track means the object moved.
    pub fn observe_vision(&mut self, fix: VisionFix) {
        if fix.probability < self.params.min_vision_probability || !fix.estimate.error_m.is_finite()
        {
            return;
        }
        self.last_vision = Some(fix);
        match self.state {
            // Unknown: nothing says the object moves, so a camera fix holds as it does for a
            // still one, until the RSSI, Doppler or a far fix says otherwise.
            MotionState::Stationary | MotionState::Unknown => match self.anchor {
                None => self.anchor = Some(anchor_of(fix)),
                Some(anchor) => {
                    let far = (anchor.x - fix.estimate.x).hypot(anchor.y - fix.estimate.y)
                        > self.params.vision_gate_m;
                    if far {
                        self.start_moving(fix.timestamp_ms);
                        self.kalman = Some(FloorKalman::new(
                            fix.estimate.x,
                            fix.estimate.y,
                            sigma_of(fix.estimate.error_m),
                            self.params.max_speed_mps,
                            fix.timestamp_ms,
                        ));
                    } else {
                        self.anchor = Some(merge_anchor(anchor, anchor_of(fix)));
                    }
                }
            },
            MotionState::Moving => {
                let params = self.params;
                let sigma = sigma_of(fix.estimate.error_m);
                match &mut self.kalman {
                    Some(kalman) => {
                        kalman.predict(fix.timestamp_ms, params.accel_mps2, params.max_speed_mps);
                        kalman.update(fix.estimate.x, fix.estimate.y, sigma);
                    }
                    None => {
                        self.kalman = Some(FloorKalman::new(
                            fix.estimate.x,
                            fix.estimate.y,
                            sigma,
                            params.max_speed_mps,
                            fix.timestamp_ms,
                        ));
                    }
                }
            }
        }
    }

    fn current_estimate(&self) -> Option<Estimate> {
        if let Some(anchor) = self.anchor {
            return Some(Estimate {
                x: anchor.x,
                y: anchor.y,
                z: anchor.z,
                error_m: anchor.variance.sqrt() * coverage_radius_per_sigma(),
            });
        }
        if let Some(mut kalman) = self
            .kalman
            .filter(|_| self.state != MotionState::Stationary)
        {
            // A moving track answers with the open window too, tentatively: the filter is
            // only committed when the window closes, but the answer should not lag a window.
            let open_window_heard = self
                .window
                .as_ref()
                .is_some_and(|w| w.moments.iter().any(|m| m.n > 0));
            let newer_than_filter = self
                .last_heard_ms
                .is_some_and(|heard| heard > kalman.timestamp_ms());
            if let (true, true, Some(fix), Some(heard_ms)) = (
                open_window_heard,
                newer_than_filter,
                self.rfid,
                self.last_heard_ms,
            ) {
                let params = self.params;
                kalman.predict(heard_ms, params.accel_mps2, params.max_speed_mps);
                kalman.update(fix.x, fix.y, sigma_of(fix.error_m));
            }
            let (x, y) = kalman.position();
            // position_sigma_m is sqrt(var x + var y): per axis it is that over sqrt 2.
            let sigma = kalman.position_sigma_m() / std::f64::consts::SQRT_2;
            return Some(Estimate {
                x,
                y,
                z: 0.0,
                error_m: sigma * coverage_radius_per_sigma(),
            });
        }
        self.rfid
    }

    /// The answer as of `now_ms` (the readings' clock), or `None` before any evidence.
    pub fn location(&self, now_ms: i64) -> Option<TrackedLocation> {
        let estimate = self.current_estimate()?;
        let (source, identity) = match (self.anchor, self.state) {
            (Some(anchor), _) => (anchor.source, anchor.probability),
            (None, MotionState::Moving | MotionState::Unknown) => match self.last_vision {
                Some(v)
                    if self
                        .kalman
                        .is_some_and(|k| k.timestamp_ms() == v.timestamp_ms) =>
                {
                    (v.source, v.probability)
                }
                _ => (FixSource::Rfid, 1.0),
            },
            _ => (FixSource::Rfid, 1.0),
        };
        let evidence_ms = [
            self.last_heard_ms,
            self.anchor.map(|a| a.timestamp_ms),
            self.last_vision.map(|v| v.timestamp_ms),
        ]
        .into_iter()
        .flatten()
        .max()?;
        Some(TrackedLocation {
            estimate,
            source,
            state: self.state,
            since_ms: if self.since_ms == i64::MIN {
                evidence_ms
            } else {
                self.since_ms
            },
            timestamp_ms: evidence_ms,
            confidence: confidence(
                estimate.error_m,
                now_ms - evidence_ms,
                identity,
                &self.params,
            ),
        })
    }
}

/// The probability that the object is within [`CONFIDENCE_RADIUS_M`] of an answer claiming
/// `error_m`, resting on evidence `age_ms` old whose identity (that it is this object at all)
/// holds with probability `identity`: the Rayleigh mass inside the radius, halved every
/// `stale_half_life_ms`.
pub fn confidence(error_m: f64, age_ms: i64, identity: f64, params: &TrackerParams) -> f64 {
    let sigma = sigma_of(error_m).max(1e-6);
    let within = 1.0 - (-(CONFIDENCE_RADIUS_M * CONFIDENCE_RADIUS_M) / (2.0 * sigma * sigma)).exp();
    let age_ms = age_ms.max(0) as f64;
    let fresh = 0.5f64.powf(age_ms / params.stale_half_life_ms.max(1) as f64);
    (identity * within * fresh).clamp(0.0, 1.0)
}

fn anchor_of(fix: VisionFix) -> Anchor {
    let sigma = sigma_of(fix.estimate.error_m);
    Anchor {
        x: fix.estimate.x,
        y: fix.estimate.y,
        z: fix.estimate.z,
        variance: sigma * sigma,
        source: fix.source,
        probability: fix.probability,
        timestamp_ms: fix.timestamp_ms,
    }
}

/// Inverse-variance mean of two fixes of a still object.
fn merge_anchor(a: Anchor, b: Anchor) -> Anchor {
    let (wa, wb) = (1.0 / a.variance.max(1e-9), 1.0 / b.variance.max(1e-9));
    let w = wa + wb;
    let newer = if b.timestamp_ms >= a.timestamp_ms {
        b
    } else {
        a
    };
    Anchor {
        x: (a.x * wa + b.x * wb) / w,
        y: (a.y * wa + b.y * wb) / w,
        z: (a.z * wa + b.z * wb) / w,
        variance: 1.0 / w,
        source: newer.source,
        probability: a.probability.max(b.probability),
        timestamp_ms: newer.timestamp_ms,
    }
}

/// Per-channel means, NaN where a channel was not heard.
fn means(moments: &[Moments]) -> Vec<f64> {
    moments
        .iter()
        .map(|m| if m.n == 0 { f64::NAN } else { m.mean })
        .collect()
}

#[cfg(test)]
mod tests;
