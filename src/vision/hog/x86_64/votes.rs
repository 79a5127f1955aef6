//! The orientation votes with 8-lane intrinsics.

use crate::vision::cpu::Avx2Fma;
use crate::vision::hog::HogScratch;
use crate::vision::hog::kernel::BlockKernel;
use crate::vision::hog::votes::ATAN_COEFFS;

/// `votes::orientation_votes` for `n` a multiple of 8 (checked), with the same arithmetic in
/// 8-lane intrinsics: the compiler's own vectorisation of it leaves up to 15 pixels a row to
/// scalar code, which costs as much as the vector part at the pyramid's narrow levels.
#[inline(always)]
pub(in crate::vision::hog) fn orientation_votes(
    _cpu: Avx2Fma,
    kernel: &BlockKernel,
    n: usize,
    s: &mut HogScratch,
) {
    // SAFETY: `_cpu` proves that this CPU has AVX2 and FMA, the callee's only requirement (it
    // checks the lengths itself).
    unsafe { orientation_votes_avx2(kernel, n, s) }
}

#[target_feature(enable = "avx2,fma")]
fn orientation_votes_avx2(kernel: &BlockKernel, n: usize, s: &mut HogScratch) {
    use std::arch::x86_64::{
        __m256i, _CMP_GT_OQ, _CMP_LT_OQ, _mm256_add_epi32, _mm256_and_ps, _mm256_and_si256,
        _mm256_blendv_ps, _mm256_castsi256_ps, _mm256_cmp_ps, _mm256_cmpgt_epi32,
        _mm256_cvttps_epi32, _mm256_div_ps, _mm256_floor_ps, _mm256_fmadd_ps, _mm256_loadu_ps,
        _mm256_max_ps, _mm256_min_ps, _mm256_mul_ps, _mm256_permute2f128_ps, _mm256_set1_epi32,
        _mm256_set1_ps, _mm256_setzero_ps, _mm256_sqrt_ps, _mm256_storeu_ps, _mm256_storeu_si256,
        _mm256_sub_epi32, _mm256_sub_ps, _mm256_unpackhi_ps, _mm256_unpacklo_ps,
    };
    use std::f32::consts::{FRAC_PI_2, PI, TAU};
    assert!(n % 8 == 0 && s.dx.len() >= n && s.dy.len() >= n);
    assert!(s.votes.len() >= 2 * n && s.bin.len() >= n);
    let bins = kernel.params.bins as i32;
    let (bins_v, last_bin) = (_mm256_set1_epi32(bins), _mm256_set1_epi32(bins - 1));
    let scale = _mm256_set1_ps(kernel.angle_scale);
    let abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff));
    let zero = _mm256_setzero_ps();
    let one = _mm256_set1_ps(1.0);
    let (dx, dy) = (s.dx.as_ptr(), s.dy.as_ptr());
    let (votes, bin) = (s.votes.as_mut_ptr(), s.bin.as_mut_ptr());
    for x in (0..n).step_by(8) {
        // SAFETY: x + 8 <= n and the buffers' lengths were asserted above.
        unsafe {
            let (gx, gy) = (_mm256_loadu_ps(dx.add(x)), _mm256_loadu_ps(dy.add(x)));
            let magnitude = _mm256_sqrt_ps(_mm256_fmadd_ps(gx, gx, _mm256_mul_ps(gy, gy)));
            // angle_0_2pi, lane by lane.
            let (ax, ay) = (_mm256_and_ps(gx, abs_mask), _mm256_and_ps(gy, abs_mask));
            let low = _mm256_min_ps(ax, ay);
            let high = _mm256_max_ps(_mm256_max_ps(ax, ay), _mm256_set1_ps(f32::MIN_POSITIVE));
            let t = _mm256_div_ps(low, high);
            let sq = _mm256_mul_ps(t, t);
            let mut p = _mm256_set1_ps(ATAN_COEFFS[7]);
            for &c in ATAN_COEFFS[..7].iter().rev() {
                p = _mm256_fmadd_ps(p, sq, _mm256_set1_ps(c));
            }
            let first_octant = _mm256_mul_ps(p, t);
            let quadrant = _mm256_blendv_ps(
                first_octant,
                _mm256_sub_ps(_mm256_set1_ps(FRAC_PI_2), first_octant),
                _mm256_cmp_ps::<_CMP_GT_OQ>(ay, ax),
            );
            let half = _mm256_blendv_ps(
                quadrant,
                _mm256_sub_ps(_mm256_set1_ps(PI), quadrant),
                _mm256_cmp_ps::<_CMP_LT_OQ>(gx, zero),
            );
            let angle = _mm256_blendv_ps(
                half,
                _mm256_sub_ps(_mm256_set1_ps(TAU), half),
                _mm256_cmp_ps::<_CMP_LT_OQ>(gy, zero),
            );
            let a = _mm256_fmadd_ps(angle, scale, _mm256_set1_ps(-0.5));
            let floor = _mm256_floor_ps(a);
            let frac = _mm256_sub_ps(a, floor);
            let lower = _mm256_mul_ps(magnitude, _mm256_sub_ps(one, frac));
            let upper = _mm256_mul_ps(magnitude, frac);
            // (lower, upper) pairs in pixel order.
            let (lo, hi) = (
                _mm256_unpacklo_ps(lower, upper),
                _mm256_unpackhi_ps(lower, upper),
            );
            _mm256_storeu_ps(votes.add(2 * x), _mm256_permute2f128_ps::<0x20>(lo, hi));
            _mm256_storeu_ps(votes.add(2 * x + 8), _mm256_permute2f128_ps::<0x31>(lo, hi));
            // floor is a whole number in [-1, 2 * bins - 1], so truncation is exact.
            let mut b = _mm256_cvttps_epi32(floor);
            b = _mm256_add_epi32(
                b,
                _mm256_and_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(0), b), bins_v),
            );
            b = _mm256_sub_epi32(b, _mm256_and_si256(_mm256_cmpgt_epi32(b, last_bin), bins_v));
            _mm256_storeu_si256(bin.add(x) as *mut __m256i, b);
        }
    }
}
