//! The horizontal pass with 4-lane fused multiply-adds, and the gathering of finished blocks.

use crate::vision::cpu::Avx2Fma;
use crate::vision::hog::HogScratch;
use crate::vision::hog::normalize::l2_hys;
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

/// `passes::finish_block_row` for the paper's layout (2x2 cells of 9 bins, tiles of two by two
/// lanes per bin; checked), with the same sums in the same order: per cell row, a block's two
/// tiles are added 8 lanes at a time and the sums transposed to OpenCV's order with shuffles
/// (the portable loop reads them one float at a time).
#[inline(always)]
pub(in crate::vision::hog) fn finish_block_row(
    _cpu: Avx2Fma,
    slot: &[f32],
    layout: &TileLayout,
    padded_len: usize,
    out: &mut [f32],
) {
    // SAFETY: `_cpu` proves that this CPU has AVX2 and FMA, the callee's only requirement (it
    // checks the lengths itself).
    unsafe { finish_block_row_avx2(slot, layout, padded_len, out) }
}

#[target_feature(enable = "avx2,fma")]
fn finish_block_row_avx2(slot: &[f32], layout: &TileLayout, padded_len: usize, out: &mut [f32]) {
    use std::arch::x86_64::{
        _mm_cvtss_f32, _mm_movehdup_ps, _mm256_add_ps, _mm256_castps256_ps128, _mm256_loadu_ps,
        _mm256_permute_ps, _mm256_permute2f128_ps, _mm256_permutevar8x32_ps, _mm256_setr_epi32,
        _mm256_shuffle_ps, _mm256_storeu_ps,
    };
    const BINS: usize = 9;
    const CELLS: usize = 2;
    const TILE: usize = (BINS + 1) * 4;
    assert!(layout.is_paper() && layout.tile_len == TILE);
    let plane_len = layout.tiles * TILE;
    assert!(padded_len >= CELLS * CELLS * BINS && slot.len() >= CELLS * plane_len);
    // Block column `col` reads tiles `col` and `col + 1`.
    assert!(out.len() / padded_len < layout.tiles);
    let bin_order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    for (col, stored) in out.chunks_exact_mut(padded_len).enumerate() {
        for cy in 0..CELLS {
            let first = slot[cy * plane_len + col * TILE..].as_ptr();
            // SAFETY: tiles `col` and `col + 1` of plane `cy` lie in `slot` (asserted above);
            // the unaligned reads of the second tile start 2 floats in and end 6 floats before
            // its end, and its last 8 floats are read whole.
            let (sums, last) = unsafe {
                let second = first.add(TILE);
                // Bins 2j and 2j + 1 in the low and high halves, the (cell column 0, 1) sums
                // in their first two lanes: lanes (k = 0, cx) of the first tile plus lanes
                // (k = 1, cx) of the second.
                let sums = [0, 1, 2, 3].map(|j| {
                    _mm256_add_ps(
                        _mm256_loadu_ps(first.add(8 * j)),
                        _mm256_loadu_ps(second.add(8 * j + 2)),
                    )
                });
                let last = _mm256_add_ps(
                    _mm256_loadu_ps(first.add(32)),
                    _mm256_permute_ps::<0xEE>(_mm256_loadu_ps(second.add(32))),
                );
                (sums, last)
            };
            // Bin 9 (the high half of `last`) folds into bin 0.
            let bin0 = _mm256_add_ps(sums[0], _mm256_permute2f128_ps::<0x81>(last, last));
            let low = _mm256_shuffle_ps::<0x44>(bin0, sums[1]);
            let high = _mm256_shuffle_ps::<0x44>(sums[2], sums[3]);
            let columns = [
                _mm256_shuffle_ps::<0x88>(low, high),
                _mm256_shuffle_ps::<0xDD>(low, high),
            ];
            let bin8 = _mm256_castps256_ps128(last);
            let bin8 = [_mm_cvtss_f32(bin8), _mm_cvtss_f32(_mm_movehdup_ps(bin8))];
            for (cx, column) in columns.into_iter().enumerate() {
                let cell = &mut stored[(cx * CELLS + cy) * BINS..][..BINS];
                // SAFETY: `cell` holds 9 floats; the store writes the first 8.
                unsafe {
                    _mm256_storeu_ps(
                        cell.as_mut_ptr(),
                        _mm256_permutevar8x32_ps(column, bin_order),
                    )
                };
                cell[8] = bin8[cx];
            }
        }
        stored[CELLS * CELLS * BINS..].fill(0.0);
        l2_hys(stored, CELLS * CELLS * BINS);
    }
}
