//! Scoring every window of a pyramid level against packed detectors.

#[cfg(target_arch = "x86_64")]
use super::x86_64;
#[cfg(target_arch = "x86_64")]
use crate::vision::cpu::Avx2Fma;
use crate::vision::cpu::{self, Isa, Portable};
use crate::vision::hog::{self, BlockGrid, HogParams};
use crate::vision::svm::LinearSvm;

/// A detector's weights re-laid out for the block grid: for each block row of the window, the
/// weights of its blocks left to right, contiguous.
#[derive(Debug, Clone, Default)]
pub(super) struct PackedDetector {
    pub(super) rows: Vec<f32>,
    pub(super) bias: f32,
}

impl PackedDetector {
    /// Each block's weights are zero-padded like the grid's blocks.
    pub(super) fn pack(&mut self, svm: &LinearSvm, params: &HogParams) {
        let (nbx, nby) = params.blocks_per_window();
        let len = params.block_len();
        let padded = hog::padded_block_len(len);
        self.rows.clear();
        for ky in 0..nby {
            for kx in 0..nbx {
                let start = (kx * nby + ky) * len;
                self.rows
                    .extend_from_slice(&svm.weights[start..start + len]);
                self.rows.resize(self.rows.len() + padded - len, 0.0);
            }
        }
        self.bias = svm.bias;
    }
}

/// All the detectors of a call, laid out for both scoring kernels, with the AVX2 kernel's
/// buffers.
#[derive(Debug, Clone, Default)]
pub(super) struct PackedDetectors {
    /// Per detector, for the portable kernel.
    pub(super) each: Vec<PackedDetector>,
    /// For the AVX2 kernel, which scores every block against every (window block, detector)
    /// at once: weight `f` of window block `(kx, ky)` of detector `d` is at
    /// `f * stride + (ky * nbx + kx) * count + d`, the rest zero.
    pub(super) by_feature: Vec<f32>,
    /// A multiple of 8 that leaves 4 readable floats from each detector group's start.
    pub(super) stride: usize,
    /// The AVX2 kernel's partial scores of the block rows in flight, `stride` per block.
    pub(super) partials: Vec<f32>,
    /// The AVX2 kernel's offsets of a window's blocks' partial scores in `partials`.
    pub(super) block_offsets: Vec<usize>,
}

impl PackedDetectors {
    pub(super) fn pack(&mut self, detectors: &[&LinearSvm], params: &HogParams) {
        self.each
            .resize_with(detectors.len(), PackedDetector::default);
        for (packed, svm) in self.each.iter_mut().zip(detectors) {
            packed.pack(svm, params);
        }
        let (nbx, nby) = params.blocks_per_window();
        let (len, count) = (params.block_len(), detectors.len());
        self.stride = ((nbx * nby - 1) * count + count.next_multiple_of(4)).next_multiple_of(8);
        self.by_feature.clear();
        self.by_feature.resize(len * self.stride, 0.0);
        for (d, svm) in detectors.iter().enumerate() {
            for ky in 0..nby {
                for kx in 0..nbx {
                    // The descriptor lists blocks column by column.
                    let start = (kx * nby + ky) * len;
                    let group = (ky * nbx + kx) * count + d;
                    for (f, &w) in svm.weights[start..start + len].iter().enumerate() {
                        self.by_feature[f * self.stride + group] = w;
                    }
                }
            }
        }
    }

    pub(super) fn len(&self) -> usize {
        self.each.len()
    }
}

/// A raw hit at one level, in that level's pixels.
#[derive(Debug, Clone, Copy)]
pub(super) struct LevelHit {
    pub(super) detector: usize,
    pub(super) x: usize,
    pub(super) y: usize,
    pub(super) score: f32,
}

/// Where a level's windows and their blocks lie in the block grid, for the scoring kernels.
pub(super) struct WindowLayout {
    /// The grid's cell step in pixels.
    pub(super) step: (usize, usize),
    /// Blocks per window across and down.
    pub(super) nbx: usize,
    pub(super) nby: usize,
    /// Floats per (padded) block, and per block row of a window in a packed detector.
    pub(super) len: usize,
    pub(super) row_len: usize,
    /// Grid cells between a window's neighbouring blocks.
    pub(super) col_step: usize,
    pub(super) row_step: usize,
    /// Windows across and down the level.
    pub(super) nx: usize,
    pub(super) ny: usize,
}

impl WindowLayout {
    /// `None` when no window fits in the level.
    pub(super) fn of(
        grid: &BlockGrid,
        params: &HogParams,
        win_stride: (usize, usize),
    ) -> Option<Self> {
        let (width, height) = grid.image_size();
        if width < params.window.0 || height < params.window.1 {
            return None;
        }
        let step = grid.step();
        let (nbx, nby) = params.blocks_per_window();
        let len = grid.padded_len();
        Some(Self {
            step,
            nbx,
            nby,
            len,
            row_len: nbx * len,
            col_step: params.block_stride.0 / step.0,
            row_step: params.block_stride.1 / step.1,
            nx: (width - params.window.0) / win_stride.0 + 1,
            ny: (height - params.window.1) / win_stride.1 + 1,
        })
    }
}

/// Scores every window of a level with every detector.
pub(super) fn score_windows(
    grid: &BlockGrid,
    params: &HogParams,
    win_stride: (usize, usize),
    packed: &mut PackedDetectors,
    threshold: f32,
    hits: &mut impl FnMut(LevelHit),
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(cpu) = Avx2Fma::detect() {
        x86_64::score_windows(cpu, grid, params, win_stride, packed, threshold, hits);
        return;
    }
    score_windows_impl::<Portable>(grid, params, win_stride, &packed.each, threshold, hits);
}

/// The portable scoring loop: two detectors at a time, 8 partial sums each.
#[inline(always)]
fn score_windows_impl<I: Isa>(
    grid: &BlockGrid,
    params: &HogParams,
    win_stride: (usize, usize),
    packed: &[PackedDetector],
    threshold: f32,
    hits: &mut impl FnMut(LevelHit),
) {
    let Some(WindowLayout {
        step,
        nbx,
        nby,
        len,
        row_len,
        col_step,
        row_step,
        nx,
        ny,
    }) = WindowLayout::of(grid, params, win_stride)
    else {
        return;
    };
    // The window's blocks of grid row `row`, as (features, offset into a packed weight row).
    let window_row = |col0: usize, row: usize, kx: usize| {
        if col_step == 1 {
            (grid.blocks(col0, row, nbx), 0)
        } else {
            (grid.blocks(col0 + kx * col_step, row, 1), kx * len)
        }
    };
    let pieces = if col_step == 1 { 1 } else { nbx };
    for iy in 0..ny {
        let y = iy * win_stride.1;
        let row0 = y / step.1;
        for ix in 0..nx {
            let x = ix * win_stride.0;
            let col0 = x / step.0;
            let mut d = 0;
            while d < packed.len() {
                // Two detectors at a time read the window's features once.
                let (scores, count) = if d + 1 < packed.len() {
                    let (a, b) = (&packed[d], &packed[d + 1]);
                    let (mut acc_a, mut acc_b) = ([0.0f32; 8], [0.0f32; 8]);
                    for ky in 0..nby {
                        let (wa, wb) = (
                            &a.rows[ky * row_len..(ky + 1) * row_len],
                            &b.rows[ky * row_len..(ky + 1) * row_len],
                        );
                        for kx in 0..pieces {
                            let (f, o) = window_row(col0, row0 + ky * row_step, kx);
                            let n = f.len();
                            cpu::dot2_acc::<I>(
                                &mut acc_a,
                                &mut acc_b,
                                f,
                                &wa[o..o + n],
                                &wb[o..o + n],
                            );
                        }
                    }
                    (
                        [a.bias + cpu::reduce(&acc_a), b.bias + cpu::reduce(&acc_b)],
                        2,
                    )
                } else {
                    let det = &packed[d];
                    let mut acc = [0.0f32; 8];
                    for ky in 0..nby {
                        let w = &det.rows[ky * row_len..(ky + 1) * row_len];
                        for kx in 0..pieces {
                            let (f, o) = window_row(col0, row0 + ky * row_step, kx);
                            cpu::dot_acc::<I>(&mut acc, f, &w[o..o + f.len()]);
                        }
                    }
                    ([det.bias + cpu::reduce(&acc), 0.0], 1)
                };
                for (k, &score) in scores[..count].iter().enumerate() {
                    if score >= threshold {
                        hits(LevelHit {
                            detector: d + k,
                            x,
                            y,
                            score,
                        });
                    }
                }
                d += count;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::hog::HogScratch;
    use crate::vision::image::ImageRef;

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn simd_scores_match_the_portable_ones() {
        use rand::{Rng, SeedableRng};
        let Some(cpu) = Avx2Fma::detect() else {
            return;
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let params = HogParams::PAPER;
        // Widths with an odd and an even number of windows per row, strides on and off the
        // block grid (partial scores of blocks no window uses), one to three detectors (weight
        // groups of 4, 7 and 11 vectors).
        for (w, h, stride) in [(88, 96, (8, 8)), (96, 104, (8, 8)), (61, 90, (4, 4))] {
            let data: Vec<u8> = (0..w * h).map(|_| rng.r#gen()).collect();
            let image = ImageRef::new(w, h, 1, &data).unwrap();
            let mut grid = BlockGrid::default();
            let step = params.grid_step(stride);
            hog::block_grid(image, &params, step, &mut HogScratch::default(), &mut grid).unwrap();
            for count in 1..=3 {
                let svms: Vec<LinearSvm> = (0..count)
                    .map(|_| LinearSvm {
                        weights: (0..972).map(|_| rng.gen_range(-1.0..1.0)).collect(),
                        bias: rng.gen_range(-1.0..1.0),
                    })
                    .collect();
                let mut packed = PackedDetectors::default();
                packed.pack(&svms.iter().collect::<Vec<_>>(), &params);
                let mut run = |simd: bool| {
                    let mut out = Vec::new();
                    let mut push = |hit: LevelHit| out.push(hit);
                    if simd {
                        x86_64::score_windows(
                            cpu,
                            &grid,
                            &params,
                            stride,
                            &mut packed,
                            f32::MIN,
                            &mut push,
                        );
                    } else {
                        score_windows_impl::<Portable>(
                            &grid,
                            &params,
                            stride,
                            &packed.each,
                            f32::MIN,
                            &mut push,
                        );
                    }
                    out.sort_by_key(|hit| (hit.detector, hit.y, hit.x));
                    out
                };
                let (fast, portable) = (run(true), run(false));
                assert_eq!(fast.len(), portable.len());
                assert_eq!(
                    fast.len(),
                    count * params.window_positions(w, h, stride).len()
                );
                for (f, p) in fast.iter().zip(&portable) {
                    assert_eq!((f.detector, f.x, f.y), (p.detector, p.x, p.y));
                    assert!(
                        (f.score - p.score).abs() < 1e-4,
                        "{} vs {}",
                        f.score,
                        p.score
                    );
                }
            }
        }
    }
}
