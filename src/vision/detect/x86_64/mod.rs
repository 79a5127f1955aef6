//! The window scores with AVX2 intrinsics, by partial scores per block.

use super::score::{LevelHit, PackedDetectors, WindowLayout};
use crate::vision::cpu::Avx2Fma;
use crate::vision::hog::{BlockGrid, HogParams};

/// `score::score_windows_impl` reorganised: each block of the grid is scored once against the
/// weights of every (window block, detector) it can be in (one broadcast feature times whole
/// vectors of weights, no horizontal sums), and a window's score is the sum of its blocks'
/// partial scores. The same products as the portable kernel, summed in another order, with
/// less than half the instructions: a window's dot product costs a load per multiply-add
/// there, and here one broadcast feature serves up to 8 multiply-adds.
pub(super) fn score_windows(
    _cpu: Avx2Fma,
    grid: &BlockGrid,
    params: &HogParams,
    win_stride: (usize, usize),
    packed: &mut PackedDetectors,
    threshold: f32,
    hits: &mut impl FnMut(LevelHit),
) {
    // SAFETY: `_cpu` proves that this CPU has AVX2 and FMA, the callee's only requirement (it
    // checks the packed layout itself).
    unsafe { score_windows_avx2(grid, params, win_stride, packed, threshold, hits) }
}

#[target_feature(enable = "avx2,fma")]
fn score_windows_avx2(
    grid: &BlockGrid,
    params: &HogParams,
    win_stride: (usize, usize),
    packed: &mut PackedDetectors,
    threshold: f32,
    hits: &mut impl FnMut(LevelHit),
) {
    use std::arch::x86_64::_mm_storeu_ps;

    let Some(WindowLayout {
        step,
        nbx,
        nby,
        col_step,
        row_step,
        nx,
        ny,
        ..
    }) = WindowLayout::of(grid, params, win_stride)
    else {
        return;
    };
    let count = packed.len();
    if count == 0 {
        return;
    }
    let (stride, block_len) = (packed.stride, grid.block_len());
    assert_eq!(
        packed.by_feature.len(),
        block_len * stride,
        "packed for another layout"
    );
    // Every window's 4-float reads of its blocks' partial scores stay inside the block's.
    assert!(stride % 8 == 0 && (nbx * nby - 1) * count + count.next_multiple_of(4) <= stride);
    let (cols, _) = grid.dims();
    let (col_gap, row_gap) = (win_stride.0 / step.0, win_stride.1 / step.1);
    // A window row needs block rows row0 + ky * row_step; the ring holds the last of them.
    let ring_rows = (nby - 1) * row_step + 1;
    let ring_row_len = cols * stride;
    let PackedDetectors {
        each,
        by_feature,
        partials,
        block_offsets,
        ..
    } = packed;
    partials.resize(ring_rows * ring_row_len, 0.0);
    block_offsets.resize(nby * nbx, 0);
    let last_row = (ny - 1) * row_gap + (nby - 1) * row_step;
    for row in 0..=last_row {
        let slot = (row % ring_rows) * ring_row_len;
        row_partials(
            grid,
            row,
            by_feature,
            stride,
            &mut partials[slot..][..ring_row_len],
        );
        let Some(row0) = row.checked_sub((nby - 1) * row_step) else {
            continue;
        };
        if row0 % row_gap != 0 {
            continue;
        }
        let y = row0 / row_gap * win_stride.1;
        // Where the window at column 0 finds the partial scores of its block (kx, ky).
        for (k, offset) in block_offsets.iter_mut().enumerate() {
            let (ky, kx) = (k / nbx, k % nbx);
            *offset = ((row0 + ky * row_step) % ring_rows) * ring_row_len
                + kx * col_step * stride
                + k * count;
        }
        for ix in 0..nx {
            let col0 = ix * col_gap;
            for d0 in (0..count).step_by(4) {
                // SAFETY: each offset plus `col0 * stride` is the start of the partial scores
                // of a block column col0 + kx * col_step < cols of a ring row, and the 4 floats
                // from (ky * nbx + kx) * count + d0 in it end by `stride` (asserted above).
                let sum =
                    unsafe { window_sum(partials.as_ptr().add(col0 * stride + d0), block_offsets) };
                let mut scores = [0.0f32; 4];
                // SAFETY: `scores` holds 4 floats.
                unsafe { _mm_storeu_ps(scores.as_mut_ptr(), sum) };
                for (k, &sum) in scores[..(count - d0).min(4)].iter().enumerate() {
                    let score = each[d0 + k].bias + sum;
                    if score >= threshold {
                        hits(LevelHit {
                            detector: d0 + k,
                            x: ix * win_stride.0,
                            y,
                            score,
                        });
                    }
                }
            }
        }
    }
}

/// The sum of the 4 floats at each of `offsets` from `base`, in two alternating sums to halve
/// the chain of dependent adds.
///
/// # Safety
/// Every `base + offset` must start 4 readable floats.
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn window_sum(base: *const f32, offsets: &[usize]) -> std::arch::x86_64::__m128 {
    use std::arch::x86_64::{_mm_add_ps, _mm_loadu_ps, _mm_setzero_ps};
    let (mut even, mut odd) = (_mm_setzero_ps(), _mm_setzero_ps());
    let mut pairs = offsets.chunks_exact(2);
    // SAFETY: the caller guarantees the reads.
    unsafe {
        for pair in &mut pairs {
            even = _mm_add_ps(even, _mm_loadu_ps(base.add(pair[0])));
            odd = _mm_add_ps(odd, _mm_loadu_ps(base.add(pair[1])));
        }
        if let [last] = pairs.remainder() {
            even = _mm_add_ps(even, _mm_loadu_ps(base.add(*last)));
        }
    }
    _mm_add_ps(even, odd)
}

/// The partial scores of every block of grid row `row`, `stride` floats per block: `out[g]`
/// of a block is the sum over f of `block[f] * by_feature[f * stride + g]`. Up to 8 vectors of
/// weights at a time, so that their sums stay in registers.
#[target_feature(enable = "avx2,fma")]
#[inline]
fn row_partials(grid: &BlockGrid, row: usize, by_feature: &[f32], stride: usize, out: &mut [f32]) {
    let (cols, _) = grid.dims();
    let blocks = grid.blocks(0, row, cols);
    let (padded, len) = (grid.padded_len(), grid.block_len());
    let vectors = stride / 8;
    let mut v = 0;
    while v < vectors {
        let n = (vectors - v).min(8);
        let (weights, out) = (&by_feature[8 * v..], &mut out[8 * v..]);
        let shape = (padded, len);
        match n {
            1 => row_partials_n::<1>(blocks, shape, weights, stride, out),
            2 => row_partials_n::<2>(blocks, shape, weights, stride, out),
            3 => row_partials_n::<3>(blocks, shape, weights, stride, out),
            4 => row_partials_n::<4>(blocks, shape, weights, stride, out),
            5 => row_partials_n::<5>(blocks, shape, weights, stride, out),
            6 => row_partials_n::<6>(blocks, shape, weights, stride, out),
            7 => row_partials_n::<7>(blocks, shape, weights, stride, out),
            _ => row_partials_n::<8>(blocks, shape, weights, stride, out),
        }
        v += n;
    }
}

/// [`row_partials`] for `N` vectors of weights.
#[target_feature(enable = "avx2,fma")]
#[inline]
fn row_partials_n<const N: usize>(
    blocks: &[f32],
    (padded, len): (usize, usize),
    weights: &[f32],
    stride: usize,
    out: &mut [f32],
) {
    use std::arch::x86_64::{
        _mm256_broadcast_ss, _mm256_fmadd_ps, _mm256_loadu_ps, _mm256_setzero_ps, _mm256_storeu_ps,
    };
    let cols = blocks.len() / padded;
    if cols == 0 || len == 0 {
        return;
    }
    assert!(len <= padded && weights.len() >= (len - 1) * stride + 8 * N);
    assert!(out.len() >= (cols - 1) * stride + 8 * N);
    for (col, block) in blocks.chunks_exact(padded).enumerate() {
        let mut sums = [_mm256_setzero_ps(); N];
        for (f, feature) in block[..len].iter().enumerate() {
            let feature = _mm256_broadcast_ss(feature);
            // SAFETY: f * stride + 8 * N <= weights.len() (asserted above).
            let row = unsafe { weights.as_ptr().add(f * stride) };
            for (k, sum) in sums.iter_mut().enumerate() {
                // SAFETY: as above, with k < N.
                *sum = _mm256_fmadd_ps(feature, unsafe { _mm256_loadu_ps(row.add(8 * k)) }, *sum);
            }
        }
        for (k, sum) in sums.into_iter().enumerate() {
            // SAFETY: col * stride + 8 * N <= out.len() (asserted above).
            unsafe { _mm256_storeu_ps(out.as_mut_ptr().add(col * stride + 8 * k), sum) };
        }
    }
}
