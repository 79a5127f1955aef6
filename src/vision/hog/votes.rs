//! Each pixel's gradient as two votes: its magnitude split between the two nearest
//! orientation bins, as OpenCV's `computeGradient` does.

use super::HogScratch;
use super::kernel::BlockKernel;
#[cfg(target_arch = "x86_64")]
use super::x86_64;
use crate::vision::cpu::{self, Isa};

/// Coefficients of atan(t) ~ t * P(t^2) on [0, 1], fitted for this crate: max error 1.4e-7 rad,
/// so the angle is atan2's to f32 precision (OpenCV's own polynomial is off by up to ~1.7e-4
/// rad).
pub(super) const ATAN_COEFFS: [f32; 8] = [
    0.999_999_34,
    -0.333_298_6,
    0.199_465_66,
    -0.139_086_3,
    0.096_421_99,
    -0.055_912_327,
    0.021_862_948,
    -0.004_054_563,
];

/// atan2(dy, dx) in [0, 2 pi), branch-free so that the vote loop vectorises. Comparisons
/// rather than `f32::min`/`max`, whose NaN rules cost blends (gradients are never NaN).
#[inline(always)]
fn angle_0_2pi<I: Isa>(dx: f32, dy: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI, TAU};
    let (ax, ay) = (dx.abs(), dy.abs());
    let (low, high) = if ax < ay { (ax, ay) } else { (ay, ax) };
    let t = low
        / if high > f32::MIN_POSITIVE {
            high
        } else {
            f32::MIN_POSITIVE
        };
    let s = t * t;
    let mut p = ATAN_COEFFS[7];
    for &c in ATAN_COEFFS[..7].iter().rev() {
        p = cpu::mul_add::<I>(p, s, c);
    }
    let first_octant = p * t;
    let quadrant = if ay > ax {
        FRAC_PI_2 - first_octant
    } else {
        first_octant
    };
    let half = if dx < 0.0 { PI - quadrant } else { quadrant };
    if dy < 0.0 { TAU - half } else { half }
}

/// Magnitude split between the two nearest bins, as OpenCV's `computeGradient` does.
#[inline(always)]
pub(super) fn orientation_votes<I: Isa>(
    isa: I,
    kernel: &BlockKernel,
    n: usize,
    s: &mut HogScratch,
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(cpu) = isa.avx2_fma().filter(|_| n % 8 == 0) {
        x86_64::orientation_votes(cpu, kernel, n, s);
        return;
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = isa;
    let bins = kernel.params.bins as i32;
    let scale = kernel.angle_scale;
    let (dx, dy) = (&s.dx[..n], &s.dy[..n]);
    let votes = &mut s.votes[..2 * n];
    let bin = &mut s.bin[..n];
    for x in 0..n {
        let (gx, gy) = (dx[x], dy[x]);
        let magnitude = cpu::mul_add::<I>(gx, gx, gy * gy).sqrt();
        let a = cpu::mul_add::<I>(angle_0_2pi::<I>(gx, gy), scale, -0.5);
        let floor = a.floor();
        let frac = a - floor;
        votes[2 * x] = magnitude * (1.0 - frac);
        votes[2 * x + 1] = magnitude * frac;
        // SAFETY: dx and dy only ever hold image gradients or zeros (also in the lanes past
        // the row), so `a` is finite and in [-0.5, 2 * bins - 0.5] and its floor fits an i32.
        let mut b: i32 = unsafe { floor.to_int_unchecked() };
        b += if b < 0 { bins } else { 0 };
        b -= if b >= bins { bins } else { 0 };
        bin[x] = b as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::cpu::{Fused, Portable};

    #[test]
    fn angle_matches_atan2_everywhere() {
        // Integer gradients as the image gives them, all four quadrants and the axes.
        let mut worst = 0.0f64;
        for dx in -255..=255 {
            for dy in (-255..=255).step_by(7) {
                if dx == 0 && dy == 0 {
                    continue;
                }
                let exact = f64::from(dy)
                    .atan2(f64::from(dx))
                    .rem_euclid(std::f64::consts::TAU);
                for got in [
                    angle_0_2pi::<Portable>(dx as f32, dy as f32),
                    angle_0_2pi::<Fused>(dx as f32, dy as f32),
                ] {
                    let mut diff = (f64::from(got) - exact).abs();
                    diff = diff.min(std::f64::consts::TAU - diff);
                    worst = worst.max(diff);
                }
            }
        }
        assert!(worst < 1e-6, "worst angle error {worst}");
    }
}
