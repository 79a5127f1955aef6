//! A constant-velocity Kalman filter on the floor plane, for an object being carried.
//!
//! The state is (x, y, vx, vy). Process noise is white acceleration (Bar-Shalom, Li and
//! Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 2001, section 6.3.2),
//! and the speed is clamped to a walking pace after every step: a carried object moves no faster
//! than the person carrying it.

/// 4x4 covariance, row-major over (x, y, vx, vy).
type Cov = [[f64; 4]; 4];

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorKalman {
    state: [f64; 4],
    cov: Cov,
    timestamp_ms: i64,
}

impl FloorKalman {
    /// Starts at a position known to `sigma_m`, at rest with an uncertain velocity.
    pub fn new(x: f64, y: f64, sigma_m: f64, speed_sigma_mps: f64, timestamp_ms: i64) -> Self {
        let mut cov = [[0.0; 4]; 4];
        cov[0][0] = sigma_m * sigma_m;
        cov[1][1] = sigma_m * sigma_m;
        cov[2][2] = speed_sigma_mps * speed_sigma_mps;
        cov[3][3] = speed_sigma_mps * speed_sigma_mps;
        Self {
            state: [x, y, 0.0, 0.0],
            cov,
            timestamp_ms,
        }
    }

    pub fn position(&self) -> (f64, f64) {
        (self.state[0], self.state[1])
    }

    pub fn timestamp_ms(&self) -> i64 {
        self.timestamp_ms
    }

    /// The RMS radial position uncertainty, sqrt(var x + var y).
    pub fn position_sigma_m(&self) -> f64 {
        (self.cov[0][0] + self.cov[1][1]).max(0.0).sqrt()
    }

    /// Moves the state to `timestamp_ms` under white acceleration of spectral density
    /// `accel_mps2`², then clamps the speed to `max_speed_mps`. Time never runs backwards.
    pub fn predict(&mut self, timestamp_ms: i64, accel_mps2: f64, max_speed_mps: f64) {
        let dt = (timestamp_ms - self.timestamp_ms) as f64 / 1000.0;
        if dt <= 0.0 {
            return;
        }
        self.timestamp_ms = timestamp_ms;
        self.state[0] += dt * self.state[2];
        self.state[1] += dt * self.state[3];
        // P = F P F^T with F = [I dt*I; 0 I], then + Q.
        let p = self.cov;
        let mut n = p;
        for i in 0..2 {
            for j in 0..2 {
                n[i][j] = p[i][j] + dt * (p[i + 2][j] + p[i][j + 2]) + dt * dt * p[i + 2][j + 2];
                n[i][j + 2] = p[i][j + 2] + dt * p[i + 2][j + 2];
                n[i + 2][j] = p[i + 2][j] + dt * p[i + 2][j + 2];
            }
        }
        let q = accel_mps2 * accel_mps2;
        for axis in 0..2 {
            n[axis][axis] += q * dt.powi(3) / 3.0;
            n[axis][axis + 2] += q * dt * dt / 2.0;
            n[axis + 2][axis] += q * dt * dt / 2.0;
            n[axis + 2][axis + 2] += q * dt;
        }
        self.cov = n;
        self.clamp_speed(max_speed_mps);
    }

    /// Folds in a position measurement with isotropic standard deviation `sigma_m` per axis.
    pub fn update(&mut self, x: f64, y: f64, sigma_m: f64) {
        let r = sigma_m * sigma_m;
        // H = [I 0]: S = P[0..2][0..2] + R, K = P[.][0..2] S^-1.
        let s = [
            [self.cov[0][0] + r, self.cov[0][1]],
            [self.cov[1][0], self.cov[1][1] + r],
        ];
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        if !det.is_finite() || det <= 0.0 {
            return;
        }
        let s_inv = [
            [s[1][1] / det, -s[0][1] / det],
            [-s[1][0] / det, s[0][0] / det],
        ];
        let mut gain = [[0.0; 2]; 4];
        for (i, row) in gain.iter_mut().enumerate() {
            for (j, g) in row.iter_mut().enumerate() {
                *g = self.cov[i][0] * s_inv[0][j] + self.cov[i][1] * s_inv[1][j];
            }
        }
        let innovation = [x - self.state[0], y - self.state[1]];
        for (i, row) in gain.iter().enumerate() {
            self.state[i] += row[0] * innovation[0] + row[1] * innovation[1];
        }
        // P = (I - K H) P
        let p = self.cov;
        for ((cov_row, p_row), k) in self.cov.iter_mut().zip(&p).zip(&gain) {
            for (j, c) in cov_row.iter_mut().enumerate() {
                *c = p_row[j] - (k[0] * p[0][j] + k[1] * p[1][j]);
            }
        }
    }

    fn clamp_speed(&mut self, max_speed_mps: f64) {
        let speed = self.state[2].hypot(self.state[3]);
        if speed > max_speed_mps && speed > 0.0 {
            let scale = max_speed_mps / speed;
            self.state[2] *= scale;
            self.state[3] *= scale;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_still_object_converges_on_the_mean_of_its_fixes() {
        let mut filter = FloorKalman::new(0.0, 0.0, 1.0, 0.5, 0);
        // Alternating fixes 0.4 m either side of (1, 1).
        for step in 1..=60 {
            filter.predict(step * 1000, 0.05, 1.4);
            let dx = if step % 2 == 0 { 0.4 } else { -0.4 };
            filter.update(1.0 + dx, 1.0, 0.5);
        }
        let (x, y) = filter.position();
        assert!((x - 1.0).abs() < 0.1 && (y - 1.0).abs() < 0.05, "{x} {y}");
        assert!(filter.position_sigma_m() < 0.5);
    }

    #[test]
    fn the_speed_never_exceeds_walking_pace() {
        let mut filter = FloorKalman::new(0.0, 0.0, 0.1, 2.0, 0);
        // A fix 10 m away a second later pulls hard; the velocity stays bounded.
        filter.predict(1000, 3.0, 1.4);
        filter.update(10.0, 0.0, 0.1);
        filter.predict(2000, 3.0, 1.4);
        let speed = filter.state[2].hypot(filter.state[3]);
        assert!(speed <= 1.4 + 1e-9, "{speed}");
    }

    #[test]
    fn time_does_not_run_backwards() {
        let mut filter = FloorKalman::new(1.0, 2.0, 0.3, 0.5, 5_000);
        let before = filter;
        filter.predict(4_000, 1.0, 1.4);
        assert_eq!(filter, before);
    }
}
