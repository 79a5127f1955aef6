//! The passes that turn a row's votes into block histograms: horizontal (per tile, with the
//! horizontal weights), vertical (the row into every cell row of every block row that holds
//! it) and the gathering of finished block rows into OpenCV's order.

use super::HogScratch;
use super::kernel::BlockKernel;
use super::normalize::l2_hys;
#[cfg(target_arch = "x86_64")]
use super::x86_64;
use crate::vision::cpu::{self, Isa};

/// Where one row's votes go. Pixel `x = tile * step + phase` votes into block columns
/// `tile - k` (`k < reach`), at pixel offset `phase + k * step` inside the block. The row
/// histogram keeps, per tile and bin, the `reach * cells_x` (k, cell column) sums side by side,
/// padded to `tile_stride` floats, so that a pixel's two votes (bins b and b + 1) update one
/// contiguous run of `2 * tile_stride` floats: one 8-lane vector in the paper's layout, and one
/// store per pixel instead of one per tap. A block's own sums are gathered from its `reach`
/// tiles when its block row is finished: the vertical pass is linear, so that is done once per
/// block row rather than once per pixel row.
#[derive(Debug, Clone, Copy)]
pub(super) struct TileLayout {
    pub(super) step: usize,
    reach: usize,
    cells_x: usize,
    pub(super) tile_stride: usize,
    /// `(bins + 1) * tile_stride`: bin `bins` takes the upper vote of the last bin, folded into
    /// bin 0 at the end.
    pub(super) tile_len: usize,
    pub(super) tiles: usize,
}

impl TileLayout {
    pub(super) fn new(kernel: &BlockKernel, step_x: usize, used_w: usize) -> TileLayout {
        let reach = kernel.params.block.0.div_ceil(step_x);
        let cells_x = kernel.cells.0;
        let tile_stride = (reach * cells_x).next_multiple_of(4);
        TileLayout {
            step: step_x,
            reach,
            cells_x,
            tile_stride,
            tile_len: (kernel.params.bins + 1) * tile_stride,
            tiles: used_w.div_ceil(step_x),
        }
    }

    /// The paper's tiles: two (k) by two cell columns, 4 lanes per bin.
    pub(super) fn is_paper(&self) -> bool {
        self.reach == 2 && self.cells_x == 2 && self.tile_stride == 4
    }

    /// Per phase, the weight of each (k, cell column) lane (zero where there is no tap).
    pub(super) fn phase_weights(&self, kernel: &BlockKernel, out: &mut Vec<f32>) {
        out.clear();
        out.resize(self.step * self.tile_stride, 0.0);
        for tap in &kernel.x_taps {
            let (phase, k) = (tap.offset % self.step, tap.offset / self.step);
            out[phase * self.tile_stride + k * self.cells_x + tap.cell] = tap.weight;
        }
    }
}

/// Sums one row's votes per (tile, bin, k, cell column) with the horizontal weights.
#[inline(always)]
pub(super) fn horizontal_pass<I: Isa>(
    isa: I,
    layout: &TileLayout,
    used_w: usize,
    s: &mut HogScratch,
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(cpu) = isa.avx2_fma().filter(|_| layout.tile_stride == 4) {
        x86_64::horizontal_pass(cpu, layout, used_w, s);
        return;
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = isa;
    // A known stride lets the compiler unroll the update.
    match layout.tile_stride {
        4 => horizontal_pass_stride::<I, 4>(layout, used_w, s),
        8 => horizontal_pass_stride::<I, 8>(layout, used_w, s),
        _ => horizontal_pass_stride::<I, 0>(layout, used_w, s),
    }
}

/// [`horizontal_pass`] with `STRIDE` lanes per bin (0: read it at run time).
#[inline(always)]
fn horizontal_pass_stride<I: Isa, const STRIDE: usize>(
    layout: &TileLayout,
    used_w: usize,
    s: &mut HogScratch,
) {
    let stride = if STRIDE == 0 {
        layout.tile_stride
    } else {
        STRIDE
    };
    // Zero on entry: the vertical pass clears it as it reads it.
    let hist = &mut s.row_hist[..layout.tiles * layout.tile_len];
    let (bin, votes) = (&s.bin[..used_w], &s.votes[..2 * used_w]);
    // Phase outer, tile inner: consecutive updates go to different tiles, so neighbouring
    // pixels with the same bin do not wait on each other's stores.
    for phase in 0..layout.step.min(used_w) {
        let weights = &s.phase_weights[phase * stride..(phase + 1) * stride];
        let mut tile_start = 0;
        for x in (phase..used_w).step_by(layout.step) {
            // bin < bins, so the run ends at or before the end of the tile.
            let start = tile_start + bin[x] as usize * stride;
            let run = &mut hist[start..start + 2 * stride];
            let (lower, upper) = run.split_at_mut(stride);
            let (vote_lower, vote_upper) = (votes[2 * x], votes[2 * x + 1]);
            for i in 0..stride {
                lower[i] = cpu::mul_add::<I>(vote_lower, weights[i], lower[i]);
                upper[i] = cpu::mul_add::<I>(vote_upper, weights[i], upper[i]);
            }
            tile_start += layout.tile_len;
        }
    }
}

/// Adds `weight * row_hist` into each `(plane, weight)` of `dests` (planes of `plane_len` floats
/// in `ring`), overwriting a plane still marked `fresh`, and zeroes `row_hist` in the last
/// update: no fill of the planes nor of the row histogram as passes of their own. The same
/// operations per element as fill-then-`axpy`, so the same bits. Plain zipped loops, which the
/// compiler vectorises.
#[inline(always)]
pub(super) fn vertical_pass<I: Isa>(
    ring: &mut [f32],
    plane_len: usize,
    row_hist: &mut [f32],
    dests: &[(usize, f32)],
    fresh: &mut [bool],
) {
    if dests.is_empty() {
        row_hist.fill(0.0);
    }
    for (j, &(plane, weight)) in dests.iter().enumerate() {
        let out = &mut ring[plane * plane_len..(plane + 1) * plane_len];
        let overwrite = fresh[plane];
        fresh[plane] = false;
        let last = j + 1 == dests.len();
        match (overwrite, last) {
            (false, false) => cpu::axpy::<I>(out, weight, row_hist),
            (true, false) => {
                for (o, &x) in out.iter_mut().zip(row_hist.iter()) {
                    *o = weight * x;
                }
            }
            (false, true) => {
                for (o, x) in out.iter_mut().zip(row_hist.iter_mut()) {
                    *o = cpu::mul_add::<I>(weight, *x, *o);
                    *x = 0.0;
                }
            }
            (true, true) => {
                for (o, x) in out.iter_mut().zip(row_hist.iter_mut()) {
                    *o = weight * *x;
                    *x = 0.0;
                }
            }
        }
    }
}

/// Gathers each block of a finished block row from its tiles (see [`TileLayout`]) into
/// OpenCV's in-block order, folding bin `bins` into bin 0, and L2-Hys normalises it; every
/// float of `out` is written, the padding with zeros. Inlined
/// so that the AVX2 build of `block_grid` gets AVX2 normalisation.
#[inline(always)]
pub(super) fn finish_block_row<I: Isa>(
    isa: I,
    slot: &[f32],
    layout: &TileLayout,
    cells: (usize, usize),
    bins: usize,
    padded_len: usize,
    out: &mut [f32],
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(cpu) = isa
        .avx2_fma()
        .filter(|_| layout.is_paper() && cells == (2, 2) && bins == 9)
    {
        x86_64::finish_block_row(cpu, slot, layout, padded_len, out);
        return;
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = isa;
    // The paper's layout gets fixed-size loops.
    if bins == 9 && layout.tile_stride == 4 {
        finish_block_row_sized::<9, 4>(slot, layout, cells, bins, padded_len, out);
    } else {
        finish_block_row_sized::<0, 0>(slot, layout, cells, bins, padded_len, out);
    }
}

/// [`finish_block_row`] for `BINS` bins and `STRIDE` lanes (0: read them at run time). Each
/// sum adds the tiles in order, and the wrapped bin's votes are summed apart before they are
/// folded into bin 0, as the AVX2 kernel does.
#[inline(always)]
fn finish_block_row_sized<const BINS: usize, const STRIDE: usize>(
    slot: &[f32],
    layout: &TileLayout,
    (cells_x, cells_y): (usize, usize),
    bins: usize,
    padded_len: usize,
    out: &mut [f32],
) {
    let bins = if BINS == 0 { bins } else { BINS };
    let stride = if STRIDE == 0 {
        layout.tile_stride
    } else {
        STRIDE
    };
    let (tile_len, plane_len) = (layout.tile_len, layout.tiles * layout.tile_len);
    let block_len = cells_x * cells_y * bins;
    for (col, stored) in out.chunks_exact_mut(padded_len).enumerate() {
        stored.fill(0.0);
        let block = &mut stored[..block_len];
        for cy in 0..cells_y {
            let plane = &slot[cy * plane_len..(cy + 1) * plane_len];
            for cx in 0..cells_x {
                let dst = &mut block[(cx * cells_y + cy) * bins..][..bins];
                let mut wrapped = 0.0;
                // Block column `col` gets offset `phase + k * step` from tile `col + k`.
                for k in 0..layout.reach {
                    let tile = &plane[(col + k) * tile_len..][..tile_len];
                    let lane = k * cells_x + cx;
                    for (b, d) in dst.iter_mut().enumerate() {
                        *d += tile[b * stride + lane];
                    }
                    wrapped += tile[bins * stride + lane];
                }
                dst[0] += wrapped;
            }
        }
        l2_hys(stored, block_len);
    }
}
