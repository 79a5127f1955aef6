//! The horizontal pass with 4-lane fused multiply-adds.

use crate::vision::cpu::Avx2Fma;
use crate::vision::hog::HogScratch;
use crate::vision::hog::passes::TileLayout;

/// `passes::horizontal_pass` for 4 lanes per bin (the paper's layout; checked): a pixel's
/// update is two 4-lane fused multiply-adds, one per bin. Not one 8-lane update over both bins:
/// that would half-overlap the runs of neighbouring bins, and a load that half-overlaps a
/// pending store waits for it to retire.
#[inline(always)]
pub(in crate::vision::hog) fn horizontal_pass(
    _cpu: Avx2Fma,
    layout: &TileLayout,
    used_w: usize,
    s: &mut HogScratch,
) {
    // SAFETY: `_cpu` proves that this CPU has AVX2 and FMA, the callee's only requirement (its
    // memory accesses rest on the scratch's invariants, see there).
    unsafe { horizontal_pass_avx2(layout, used_w, s) }
}

#[target_feature(enable = "avx2,fma")]
fn horizontal_pass_avx2(layout: &TileLayout, used_w: usize, s: &mut HogScratch) {
    use std::arch::x86_64::{_mm_fmadd_ps, _mm_loadu_ps, _mm_set1_ps, _mm_storeu_ps};
    const STRIDE: usize = 4;
    assert_eq!(layout.tile_stride, STRIDE);
    // Zero on entry: the vertical pass clears it as it reads it.
    let hist = &mut s.row_hist[..layout.tiles * layout.tile_len];
    let (bin, votes) = (&s.bin[..used_w], &s.votes[..2 * used_w]);
    let ptr = hist.as_mut_ptr();
    // Phase outer, tile inner, as in `horizontal_pass_stride`.
    for phase in 0..layout.step.min(used_w) {
        let weights = &s.phase_weights[phase * STRIDE..(phase + 1) * STRIDE];
        // SAFETY: `weights` holds 4 floats.
        let weights = unsafe { _mm_loadu_ps(weights.as_ptr()) };
        let mut tile_start = 0;
        for x in (phase..used_w).step_by(layout.step) {
            let start = tile_start + bin[x] as usize * STRIDE;
            debug_assert!(start + 2 * STRIDE <= hist.len());
            // SAFETY: votes has 2 * used_w floats; bin[x] < bins (orientation_votes wraps every
            // bin into 0..bins), so the 8 floats from `start` end at or before the end of tile
            // x / step < layout.tiles, inside `hist`.
            unsafe {
                let run = ptr.add(start);
                let lower = _mm_set1_ps(*votes.get_unchecked(2 * x));
                let upper = _mm_set1_ps(*votes.get_unchecked(2 * x + 1));
                _mm_storeu_ps(run, _mm_fmadd_ps(lower, weights, _mm_loadu_ps(run)));
                let run = run.add(STRIDE);
                _mm_storeu_ps(run, _mm_fmadd_ps(upper, weights, _mm_loadu_ps(run)));
            }
            tile_start += layout.tile_len;
        }
    }
}
