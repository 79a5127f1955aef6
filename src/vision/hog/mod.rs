//! Dense HOG that reproduces OpenCV 4.14's `HOGDescriptor` for any window, block, cell and bin
//! configuration, on gray or RGB images (see docs/ARCHITECTURE.md, Vision).
//!
//! The work is done once per image, not once per window: gradients, block histograms and L2-Hys
//! normalisation produce a [`BlockGrid`] (every block position on a grid), and a window's
//! descriptor is a set of slices of it. The grid spacing is gcd(window stride, block stride), the
//! same grid OpenCV caches blocks on.
//!
//! Each block histogram weights a pixel by a Gaussian times bilinear cell weights. Both factors
//! are separable in x and y, so a row's votes are first summed horizontally per (block column,
//! cell column) and then added, with the vertical weight, into every block row that contains the
//! row. The horizontal pass is a few scattered adds per pixel; the vertical pass is long dense
//! `axpy`s over whole block rows.
//!
//! [`block_grid`] runs that pipeline one image row at a time: `gradient` (centred derivatives
//! and OpenCV's RGB channel choice), `votes` (each pixel's magnitude split between its two
//! nearest bins), `passes` (horizontal pass, vertical pass, gathering finished blocks) and
//! `normalize` (L2-Hys). `params`, `kernel` and `grid` hold the layout, its weight tables and the
//! result; `descriptors` is the per-window API. `x86_64` holds AVX2 builds of the hot loops.

mod descriptors;
mod gradient;
mod grid;
mod kernel;
mod normalize;
mod params;
mod passes;
mod votes;
#[cfg(target_arch = "x86_64")]
mod x86_64;

pub use descriptors::{HogDescriptors, compute, compute_with, window_descriptor};
pub use grid::BlockGrid;
pub(crate) use grid::padded_block_len;
pub use params::HogParams;

#[cfg(target_arch = "x86_64")]
use super::cpu::Avx2Fma;
use super::cpu::{Isa, Portable};
use super::error::VisionError;
use super::image::ImageRef;
use gradient::{PlanarRows, gradient_row};
use kernel::BlockKernel;
use passes::{TileLayout, finish_block_row, horizontal_pass, vertical_pass};
use votes::orientation_votes;

/// Buffers reused from image to image (one per worker thread).
#[derive(Debug, Clone, Default)]
pub struct HogScratch {
    kernel: Option<BlockKernel>,
    dx: Vec<f32>,
    dy: Vec<f32>,
    /// Lower bin of each pixel's vote (the upper one is the next, see [`TileLayout`]).
    bin: Vec<u32>,
    /// Each pixel's (lower bin, upper bin) vote, interleaved.
    votes: Vec<f32>,
    /// Per pixel phase (x mod grid step): the horizontal weights of its `tile_stride` lanes
    /// (see [`TileLayout`]), zero where the phase has no tap.
    phase_weights: Vec<f32>,
    /// One row's votes per (tile, bin, k, cell column); all zero between rows.
    row_hist: Vec<f32>,
    /// Per block row in flight (`ring_len` of them), its cell rows' planes.
    ring: Vec<f32>,
    /// Per ring plane: not yet written since its block row started.
    fresh: Vec<bool>,
    /// This row's (ring plane, vertical weight) updates.
    dests: Vec<(usize, f32)>,
    planes: PlanarRows,
}

/// Computes the normalised block histograms of `image` on a grid of spacing `step` (which must
/// divide the block stride) into `grid`, reusing its allocation.
pub fn block_grid(
    image: ImageRef<'_>,
    params: &HogParams,
    step: (usize, usize),
    scratch: &mut HogScratch,
    grid: &mut BlockGrid,
) -> Result<(), VisionError> {
    params.validate()?;
    if step.0 == 0
        || step.1 == 0
        || params.block_stride.0 % step.0 != 0
        || params.block_stride.1 % step.1 != 0
    {
        return Err(VisionError::HogParams(format!(
            "grid step {step:?} must divide the block stride {:?}",
            params.block_stride
        )));
    }
    // Taken out of the scratch while it runs (not cloned: pyramids call this once per level).
    let kernel = match scratch.kernel.take() {
        Some(kernel) if kernel.params == *params => kernel,
        _ => BlockKernel::new(params),
    };
    #[cfg(target_arch = "x86_64")]
    if let Some(cpu) = Avx2Fma::detect() {
        x86_64::block_grid(cpu, image, &kernel, step, scratch, grid);
        scratch.kernel = Some(kernel);
        return Ok(());
    }
    block_grid_impl(Portable, image, &kernel, step, scratch, grid);
    scratch.kernel = Some(kernel);
    Ok(())
}

/// The whole pipeline for one instruction set (see the module docs).
#[inline(always)]
fn block_grid_impl<I: Isa>(
    isa: I,
    image: ImageRef<'_>,
    kernel: &BlockKernel,
    step: (usize, usize),
    scratch: &mut HogScratch,
    grid: &mut BlockGrid,
) {
    let params = &kernel.params;
    let (width, height) = (image.width(), image.height());
    let (block_w, block_h) = params.block;
    let bins = params.bins;
    let cells_y = kernel.cells.1;
    let block_len = params.block_len();
    let (cols, rows) = if width >= block_w && height >= block_h {
        (
            (width - block_w) / step.0 + 1,
            (height - block_h) / step.1 + 1,
        )
    } else {
        (0, 0)
    };
    let padded_len = padded_block_len(block_len);
    grid.reset(step, (cols, rows), block_len, (width, height));
    if cols == 0 || rows == 0 {
        return;
    }

    // Only pixels that some block covers are needed.
    let used_w = (cols - 1) * step.0 + block_w;
    let used_h = (rows - 1) * step.1 + block_h;
    let layout = TileLayout::new(kernel, step.0, used_w);
    let plane_len = layout.tiles * layout.tile_len;
    let slot_len = plane_len * cells_y;
    let ring_len = block_h.div_ceil(step.1);

    let s = scratch;
    // Whole 8-lane vectors for the vote loop (the extra lanes are computed and not used).
    let vote_w = used_w.next_multiple_of(8);
    s.dx.resize(vote_w, 0.0);
    s.dy.resize(vote_w, 0.0);
    s.votes.resize(2 * vote_w, 0.0);
    s.bin.resize(vote_w, 0);
    // The vertical pass leaves the row histogram zeroed for the next row.
    s.row_hist.clear();
    s.row_hist.resize(plane_len, 0.0);
    s.ring.resize(slot_len * ring_len, 0.0);
    s.fresh.clear();
    s.fresh.resize(cells_y * ring_len, true);
    layout.phase_weights(kernel, &mut s.phase_weights);

    s.planes.reset(width);
    for y in 0..used_h {
        gradient_row(isa, image, y, used_w, &mut s.planes, &mut s.dx, &mut s.dy);
        orientation_votes(isa, kernel, vote_w, s);
        horizontal_pass(isa, &layout, used_w, s);

        // Block rows containing pixel row y: by <= y < by + block_h. Each gets the row's
        // histogram into the cell rows its offset votes into; a block row starting here
        // overwrites its planes instead of adding to them.
        let first = (y + 1).saturating_sub(block_h).div_ceil(step.1);
        let last = (y / step.1).min(rows - 1);
        s.dests.clear();
        for block_row in first..=last {
            let slot = block_row % ring_len;
            let offset = y - block_row * step.1;
            if offset == 0 {
                s.fresh[slot * cells_y..(slot + 1) * cells_y].fill(true);
            }
            for &(cell_row, weight) in &kernel.y_taps[offset] {
                s.dests.push((slot * cells_y + cell_row, weight));
            }
        }
        vertical_pass::<I>(
            &mut s.ring,
            plane_len,
            &mut s.row_hist[..plane_len],
            &s.dests,
            &mut s.fresh,
        );
        for block_row in first..=last {
            let slot_start = (block_row % ring_len) * slot_len;
            let offset = y - block_row * step.1;
            if offset == block_h - 1 {
                // A cell row no pixel row voted into (none in OpenCV's layouts) is zero.
                let planes = (block_row % ring_len) * cells_y..(block_row % ring_len + 1) * cells_y;
                for plane in planes {
                    if s.fresh[plane] {
                        s.ring[plane * plane_len..(plane + 1) * plane_len].fill(0.0);
                        s.fresh[plane] = false;
                    }
                }
                let slot = &s.ring[slot_start..slot_start + slot_len];
                let out = grid.row_mut(block_row);
                finish_block_row(isa, slot, &layout, kernel.cells, bins, padded_len, out);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn simd_build_matches_the_portable_one_on_random_images() {
        use rand::{Rng, SeedableRng};
        let Some(cpu) = Avx2Fma::detect() else {
            return;
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let odd = HogParams {
            window: (48, 40),
            block: (24, 16),
            block_stride: (12, 8),
            cell: (12, 8),
            bins: 7,
        };
        let layouts = [
            (HogParams::PAPER, (8, 8)),
            (HogParams::PAPER, (4, 4)),
            (odd, (12, 8)),
            (odd, (6, 4)),
        ];
        let mut scratch = HogScratch::default();
        let (mut portable, mut simd) = (BlockGrid::default(), BlockGrid::default());
        // Odd widths leave tails after the 8-lane loops and OpenCV's 4-lane RGB loop.
        for (w, h) in [(37, 83), (101, 97), (64, 128)] {
            for cn in [1, 3] {
                let data: Vec<u8> = (0..w * h * cn).map(|_| rng.r#gen()).collect();
                let image = ImageRef::new(w, h, cn, &data).unwrap();
                for (params, step) in layouts {
                    let kernel = BlockKernel::new(&params);
                    block_grid_impl(Portable, image, &kernel, step, &mut scratch, &mut portable);
                    x86_64::block_grid(cpu, image, &kernel, step, &mut scratch, &mut simd);
                    assert_eq!(simd.dims(), portable.dims());
                    let worst = portable
                        .values()
                        .iter()
                        .zip(simd.values())
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0f32, f32::max);
                    assert!(worst < 1e-5, "{w}x{h}x{cn} {params:?} {step:?}: {worst}");
                }
            }
        }
    }
}
