//! Dense HOG that reproduces OpenCV 4.14's `HOGDescriptor` (DESIGN section 6) for any window,
//! block, cell and bin configuration, on gray or RGB images.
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

use std::path::Path;

use serde::Serialize;

use super::cpu;
use super::error::VisionError;
use super::image::{ImageRef, LoadedImage};

/// OpenCV's `L2HysThreshold` default: normalised values are clipped here before renormalising.
const L2HYS_CLIP: f32 = 0.2;
/// OpenCV's `normalizeBlockHistogram` adds `0.1 * block length` to the first L2 norm.
const L2HYS_FIRST_EPS_PER_FEATURE: f32 = 0.1;
/// ... and `1e-3` to the second.
const L2HYS_SECOND_EPS: f32 = 1e-3;

/// Window, block, block stride and cell sizes in pixels as `(width, height)`, and the number of
/// unsigned orientation bins over 0..180 degrees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
pub struct HogParams {
    pub window: (usize, usize),
    pub block: (usize, usize),
    pub block_stride: (usize, usize),
    pub cell: (usize, usize),
    pub bins: usize,
}

impl HogParams {
    /// The paper's layout, `cv2.HOGDescriptor((32,80),(16,16),(8,8),(8,8),9)`: 972 features.
    pub const PAPER: HogParams = HogParams {
        window: (32, 80),
        block: (16, 16),
        block_stride: (8, 8),
        cell: (8, 8),
        bins: 9,
    };

    /// OpenCV's default people-detector layout (64x128 window, 3780 features).
    pub const OPENCV_PEOPLE: HogParams = HogParams {
        window: (64, 128),
        ..HogParams::PAPER
    };

    /// The paper's block layout with another window size.
    pub fn with_window(width: usize, height: usize) -> HogParams {
        HogParams {
            window: (width, height),
            ..HogParams::PAPER
        }
    }

    /// Checks the constraints OpenCV asserts: blocks are whole cells and tile the window.
    pub fn validate(&self) -> Result<(), VisionError> {
        let fail = |why: String| Err(VisionError::HogParams(why));
        let sizes = [self.window, self.block, self.block_stride, self.cell];
        if sizes.iter().any(|&(w, h)| w == 0 || h == 0) || self.bins == 0 {
            return fail(format!(
                "all sizes and the bin count must be positive: {self:?}"
            ));
        }
        if self.bins > 255 {
            return fail(format!("at most 255 bins, got {}", self.bins));
        }
        if self.block.0 > self.window.0 || self.block.1 > self.window.1 {
            return fail(format!(
                "block {:?} is larger than window {:?}",
                self.block, self.window
            ));
        }
        if self.block.0 % self.cell.0 != 0 || self.block.1 % self.cell.1 != 0 {
            return fail(format!(
                "block {:?} is not a whole number of cells {:?}",
                self.block, self.cell
            ));
        }
        if (self.window.0 - self.block.0) % self.block_stride.0 != 0
            || (self.window.1 - self.block.1) % self.block_stride.1 != 0
        {
            return fail(format!(
                "blocks {:?} at stride {:?} do not tile window {:?}",
                self.block, self.block_stride, self.window
            ));
        }
        Ok(())
    }

    pub fn cells_per_block(&self) -> (usize, usize) {
        (self.block.0 / self.cell.0, self.block.1 / self.cell.1)
    }

    /// Features per block: cells per block times bins.
    pub fn block_len(&self) -> usize {
        let (cx, cy) = self.cells_per_block();
        cx * cy * self.bins
    }

    pub fn blocks_per_window(&self) -> (usize, usize) {
        (
            (self.window.0 - self.block.0) / self.block_stride.0 + 1,
            (self.window.1 - self.block.1) / self.block_stride.1 + 1,
        )
    }

    /// Features per window (OpenCV's `getDescriptorSize`).
    pub fn descriptor_len(&self) -> usize {
        let (bx, by) = self.blocks_per_window();
        bx * by * self.block_len()
    }

    /// The block grid spacing that serves windows placed every `win_stride` pixels.
    pub fn grid_step(&self, win_stride: (usize, usize)) -> (usize, usize) {
        (
            gcd(win_stride.0, self.block_stride.0),
            gcd(win_stride.1, self.block_stride.1),
        )
    }

    /// Top-left corners of the windows of an image, row-major (OpenCV's `compute` order).
    pub fn window_positions(
        &self,
        width: usize,
        height: usize,
        win_stride: (usize, usize),
    ) -> Vec<(usize, usize)> {
        if width < self.window.0 || height < self.window.1 {
            return Vec::new();
        }
        let nx = (width - self.window.0) / win_stride.0 + 1;
        let ny = (height - self.window.1) / win_stride.1 + 1;
        (0..ny)
            .flat_map(|iy| (0..nx).map(move |ix| (ix * win_stride.0, iy * win_stride.1)))
            .collect()
    }
}

impl Default for HogParams {
    fn default() -> Self {
        HogParams::PAPER
    }
}

fn gcd(mut a: usize, mut b: usize) -> usize {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Normalised block histograms of one image at every block position of a grid.
///
/// Block `(col, row)` has its top-left pixel at `(col * step.0, row * step.1)`; its features are
/// in OpenCV's in-block order `(cell_x * cells_y + cell_y) * bins + bin`.
#[derive(Debug, Clone, Default)]
pub struct BlockGrid {
    step: (usize, usize),
    cols: usize,
    rows: usize,
    block_len: usize,
    /// Floats per stored block: `block_len` rounded up to a multiple of 8, zero-padded, so that
    /// runs of blocks are whole SIMD vectors.
    padded_len: usize,
    image_size: (usize, usize),
    values: Vec<f32>,
}

impl BlockGrid {
    pub fn step(&self) -> (usize, usize) {
        self.step
    }

    /// Number of block positions across and down.
    pub fn dims(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    pub fn image_size(&self) -> (usize, usize) {
        self.image_size
    }

    pub fn block_len(&self) -> usize {
        self.block_len
    }

    /// Floats between the starts of consecutive blocks (see [`BlockGrid::blocks`]).
    pub fn padded_len(&self) -> usize {
        self.padded_len
    }

    pub fn block(&self, col: usize, row: usize) -> &[f32] {
        let start = (row * self.cols + col) * self.padded_len;
        &self.values[start..start + self.block_len]
    }

    /// `count` consecutive blocks of one grid row as one slice, each padded with zeros to
    /// `padded_len` floats.
    pub fn blocks(&self, col: usize, row: usize, count: usize) -> &[f32] {
        let start = (row * self.cols + col) * self.padded_len;
        &self.values[start..start + count * self.padded_len]
    }

    /// Writes the descriptor of the window whose top-left corner is `(x, y)` (a multiple of the
    /// grid step, window inside the image) in OpenCV's order: blocks column by column.
    pub fn window_descriptor(&self, params: &HogParams, x: usize, y: usize, out: &mut Vec<f32>) {
        let (nbx, nby) = params.blocks_per_window();
        out.clear();
        for kx in 0..nbx {
            for ky in 0..nby {
                let col = (x + kx * params.block_stride.0) / self.step.0;
                let row = (y + ky * params.block_stride.1) / self.step.1;
                out.extend_from_slice(self.block(col, row));
            }
        }
    }
}

/// Stored length of a block of `block_len` features: whole 8-float vectors.
pub(crate) fn padded_block_len(block_len: usize) -> usize {
    block_len.next_multiple_of(8)
}

/// One horizontal weight of a block: pixel column `offset` votes into cell column `cell`.
#[derive(Debug, Clone, Copy)]
struct Tap {
    offset: usize,
    cell: usize,
    weight: f32,
}

/// Tables derived from the parameters: separable Gaussian x bilinear weights.
#[derive(Debug, Clone)]
struct BlockKernel {
    params: HogParams,
    cells: (usize, usize),
    /// Horizontal taps, sorted by pixel offset.
    x_taps: Vec<Tap>,
    /// For each block row offset, the cell rows it votes into with their weights.
    y_taps: Vec<Vec<(usize, f32)>>,
    /// OpenCV's `angleScale` for unsigned gradients: bins / pi, rounded to f32.
    angle_scale: f32,
}

impl BlockKernel {
    fn new(params: &HogParams) -> BlockKernel {
        let sigma = (params.block.0 + params.block.1) as f64 / 8.0;
        let gauss_scale = 1.0 / (2.0 * sigma * sigma);
        let cells = params.cells_per_block();
        // Per axis: Gaussian centred on the block middle (size / 2, not size / 2 - 0.5, as in
        // OpenCV), times the bilinear weights to the two nearest cell centres inside the block.
        let axis = |size: usize, cell: usize, count: usize| -> Vec<Vec<(usize, f32)>> {
            (0..size)
                .map(|j| {
                    let d = j as f64 - size as f64 * 0.5;
                    let gauss = (-(d * d) * gauss_scale).exp();
                    let pos = (j as f32 + 0.5) / cell as f32 - 0.5;
                    let first = pos.floor();
                    let frac = f64::from(pos - first);
                    let first = first as i64;
                    let mut taps = Vec::with_capacity(2);
                    for (c, w) in [(first, 1.0 - frac), (first + 1, frac)] {
                        if c >= 0 && (c as usize) < count {
                            taps.push((c as usize, (gauss * w) as f32));
                        }
                    }
                    taps
                })
                .collect()
        };
        let x_axis = axis(params.block.0, params.cell.0, cells.0);
        let x_taps = x_axis
            .iter()
            .enumerate()
            .flat_map(|(offset, taps)| {
                taps.iter().map(move |&(cell, weight)| Tap {
                    offset,
                    cell,
                    weight,
                })
            })
            .collect();
        BlockKernel {
            params: *params,
            cells,
            x_taps,
            y_taps: axis(params.block.1, params.cell.1, cells.1),
            angle_scale: (params.bins as f64 / std::f64::consts::PI) as f32,
        }
    }
}

/// Buffers reused from image to image (one per worker thread).
#[derive(Debug, Clone, Default)]
pub struct HogScratch {
    kernel: Option<BlockKernel>,
    dx: Vec<f32>,
    dy: Vec<f32>,
    /// Lower bin of each pixel's vote (the upper one is the next, see `HIST_STRIDE`).
    bin: Vec<u32>,
    /// Each pixel's (lower bin, upper bin) vote, interleaved.
    votes: Vec<f32>,
    /// Per pixel phase (x mod grid step): the horizontal weights of its `tile_stride` lanes
    /// (see [`TileLayout`]), zero where the phase has no tap.
    phase_weights: Vec<f32>,
    row_hist: Vec<f32>,
    ring: Vec<f32>,
    planes: PlanarRows,
}

/// RGB rows split into three f32 planes, for the last three image rows used (slot = row % 3),
/// so the colour gradient reads contiguous floats.
#[derive(Debug, Clone, Default)]
struct PlanarRows {
    width: usize,
    data: Vec<f32>,
    rows: [usize; 3],
}

impl PlanarRows {
    fn reset(&mut self, width: usize) {
        self.width = width;
        self.data.resize(9 * width, 0.0);
        self.rows = [usize::MAX; 3];
    }

    #[inline(always)]
    fn load(&mut self, image: ImageRef<'_>, y: usize) {
        let slot = y % 3;
        if self.rows[slot] == y {
            return;
        }
        let w = self.width;
        let row = image.row(y);
        let planes = &mut self.data[slot * 3 * w..(slot + 1) * 3 * w];
        let (r, gb) = planes.split_at_mut(w);
        let (g, b) = gb.split_at_mut(w);
        for (x, px) in row.chunks_exact(3).enumerate() {
            r[x] = f32::from(px[0]);
            g[x] = f32::from(px[1]);
            b[x] = f32::from(px[2]);
        }
        self.rows[slot] = y;
    }

    /// The (red, green, blue) planes of a loaded row.
    fn get(&self, y: usize) -> [&[f32]; 3] {
        let w = self.width;
        let base = (y % 3) * 3 * w;
        [0, 1, 2].map(|c| &self.data[base + c * w..base + (c + 1) * w])
    }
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
    if cpu::has_avx2_fma() {
        // SAFETY: the CPU supports AVX2 and FMA (checked just above).
        unsafe { block_grid_avx2(image, &kernel, step, scratch, grid) };
        scratch.kernel = Some(kernel);
        return Ok(());
    }
    block_grid_impl::<false>(image, &kernel, step, scratch, grid);
    scratch.kernel = Some(kernel);
    Ok(())
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn block_grid_avx2(
    image: ImageRef<'_>,
    kernel: &BlockKernel,
    step: (usize, usize),
    scratch: &mut HogScratch,
    grid: &mut BlockGrid,
) {
    block_grid_impl::<true>(image, kernel, step, scratch, grid);
}

#[inline(always)]
fn block_grid_impl<const FMA: bool>(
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
    grid.step = step;
    grid.cols = cols;
    grid.rows = rows;
    grid.block_len = block_len;
    grid.padded_len = padded_len;
    grid.image_size = (width, height);
    grid.values.clear();
    grid.values.resize(cols * rows * padded_len, 0.0);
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
    s.row_hist.resize(plane_len, 0.0);
    s.ring.resize(slot_len * ring_len, 0.0);
    layout.phase_weights(kernel, &mut s.phase_weights);

    s.planes.reset(width);
    for y in 0..used_h {
        gradient_row::<FMA>(image, y, used_w, &mut s.planes, &mut s.dx, &mut s.dy);
        orientation_votes::<FMA>(kernel, vote_w, s);
        horizontal_pass::<FMA>(&layout, used_w, s);
        let row_hist = &s.row_hist[..];

        // Block rows containing pixel row y: by <= y < by + block_h.
        let first = (y + 1).saturating_sub(block_h).div_ceil(step.1);
        let last = (y / step.1).min(rows - 1);
        for block_row in first..=last {
            let slot_start = (block_row % ring_len) * slot_len;
            let slot = &mut s.ring[slot_start..slot_start + slot_len];
            let offset = y - block_row * step.1;
            if offset == 0 {
                slot.fill(0.0);
            }
            for &(cell_row, weight) in &kernel.y_taps[offset] {
                let plane = &mut slot[cell_row * plane_len..(cell_row + 1) * plane_len];
                cpu::axpy::<FMA>(plane, weight, row_hist);
            }
            if offset == block_h - 1 {
                let out = &mut grid.values[block_row * cols * padded_len..][..cols * padded_len];
                finish_block_row(slot, &layout, kernel.cells, bins, padded_len, out);
            }
        }
    }
}

/// OpenCV's BORDER_REFLECT_101 index (`gfedcb|abcdefgh|gfedcba`).
fn reflect101(i: isize, len: usize) -> usize {
    if len == 1 {
        return 0;
    }
    let len = len as isize;
    let mut i = i;
    while i < 0 || i >= len {
        i = if i < 0 { -i } else { 2 * len - 2 - i };
    }
    i as usize
}

/// (dx, dy, dx^2 + dy^2) of one colour channel at one pixel.
type ChannelGradient = (f32, f32, f32);

/// Centred [-1, 0, 1] derivatives of row `y` for pixels `0..used_w`, borders reflected as in
/// OpenCV (of the whole image). For RGB, each pixel keeps the channel with the largest
/// dx^2 + dy^2, breaking ties as OpenCV 4.14 does: in its 4-lane loop (columns below
/// 4 * floor(width / 4)) blue, then green win ties; in its scalar tail red, then green win.
/// `SIMD`: the build has AVX2 (only then true).
#[inline(always)]
fn gradient_row<const SIMD: bool>(
    image: ImageRef<'_>,
    y: usize,
    used_w: usize,
    planes: &mut PlanarRows,
    dx: &mut [f32],
    dy: &mut [f32],
) {
    let (width, height) = (image.width(), image.height());
    let (y_prev, y_next) = (
        reflect101(y as isize - 1, height),
        reflect101(y as isize + 1, height),
    );
    let row = image.row(y);
    let prev = image.row(y_prev);
    let next = image.row(y_next);
    let left = |x: usize| reflect101(x as isize - 1, width);
    let right = |x: usize| reflect101(x as isize + 1, width);
    if image.channels() == 1 {
        for x in 0..used_w {
            dy[x] = f32::from(next[x]) - f32::from(prev[x]);
        }
        // Interior columns have both neighbours inside the image.
        let interior_end = used_w.min(width.saturating_sub(1));
        if interior_end > 1 {
            let out = &mut dx[1..interior_end];
            for ((d, &r), &l) in out.iter_mut().zip(&row[2..]).zip(&row[..interior_end - 1]) {
                *d = f32::from(r) - f32::from(l);
            }
        }
        for x in [0, width - 1] {
            if x < used_w {
                dx[x] = f32::from(row[right(x)]) - f32::from(row[left(x)]);
            }
        }
        return;
    }
    let lane_end = (width / 4 * 4).min(used_w);
    let pixel = |x: usize, l: usize, r: usize| {
        let (l, r, c) = (l * 3, r * 3, x * 3);
        let grad = |k: usize| {
            let gx = f32::from(row[r + k]) - f32::from(row[l + k]);
            let gy = f32::from(next[c + k]) - f32::from(prev[c + k]);
            (gx, gy, gx * gx + gy * gy)
        };
        (grad(0), grad(1), grad(2))
    };
    let lane_rule = |(red, green, blue): (ChannelGradient, ChannelGradient, ChannelGradient)| {
        let red_or_green = if red.2 > green.2 { red } else { green };
        if red_or_green.2 > blue.2 {
            red_or_green
        } else {
            blue
        }
    };
    // Interior pixels of OpenCV's 4-lane loop need no border reflection; written branch-free
    // over whole rows so that it vectorises.
    let interior_end = lane_end.min(width.saturating_sub(1));
    #[cfg(target_arch = "x86_64")]
    if SIMD && interior_end > 8 {
        // SAFETY: SIMD is only true in the build inside `block_grid_avx2` (AVX2 checked);
        // rows hold 3 * width bytes and interior_end <= width - 1.
        unsafe { rgb_interior_avx2(row, prev, next, interior_end, dx, dy) };
    } else if interior_end > 1 {
        rgb_interior_planes(image, [y_prev, y, y_next], interior_end, planes, dx, dy);
    }
    #[cfg(not(target_arch = "x86_64"))]
    if interior_end > 1 {
        rgb_interior_planes(image, [y_prev, y, y_next], interior_end, planes, dx, dy);
    }
    let border = (0..used_w.min(1)).chain(interior_end.max(1)..used_w);
    for x in border {
        let channels = pixel(x, left(x), right(x));
        let best = if x < lane_end {
            lane_rule(channels)
        } else {
            let (red, green, blue) = channels;
            let mut best = red;
            if best.2 < green.2 {
                best = green;
            }
            if best.2 < blue.2 {
                best = blue;
            }
            best
        };
        dx[x] = best.0;
        dy[x] = best.1;
    }
}

/// Interior pixels `1..interior_end` of an RGB row (no border reflection, OpenCV's 4-lane tie
/// rule) from f32 planes, written branch-free over whole rows so that it vectorises.
#[inline(always)]
fn rgb_interior_planes(
    image: ImageRef<'_>,
    [y_prev, y, y_next]: [usize; 3],
    interior_end: usize,
    planes: &mut PlanarRows,
    dx: &mut [f32],
    dy: &mut [f32],
) {
    {
        for r in [y_prev, y, y_next] {
            planes.load(image, r);
        }
        let [cur_r, cur_g, cur_b] = planes.get(y);
        let [up_r, up_g, up_b] = planes.get(y_prev);
        let [down_r, down_g, down_b] = planes.get(y_next);
        let n = interior_end - 1;
        let (dx_out, dy_out) = (&mut dx[1..interior_end], &mut dy[1..interior_end]);
        for i in 0..n {
            // Pixel x = i + 1.
            let grad = |cur: &[f32], up: &[f32], down: &[f32]| {
                let gx = cur[i + 2] - cur[i];
                let gy = down[i + 1] - up[i + 1];
                (gx, gy, gx * gx + gy * gy)
            };
            let r = grad(cur_r, up_r, down_r);
            let g = grad(cur_g, up_g, down_g);
            let b = grad(cur_b, up_b, down_b);
            let pick_red = r.2 > g.2;
            let (cx, cy, cm) = (
                if pick_red { r.0 } else { g.0 },
                if pick_red { r.1 } else { g.1 },
                if pick_red { r.2 } else { g.2 },
            );
            let pick_blue = cm <= b.2;
            dx_out[i] = if pick_blue { b.0 } else { cx };
            dy_out[i] = if pick_blue { b.1 } else { cy };
        }
    }
}

/// [`rgb_interior_planes`] straight from the interleaved bytes, 8 pixels at a time: each
/// group of 8 pixels' 24 bytes is split into channels with byte shuffles and widened to f32.
/// The last group overlaps the one before it (the same pixels get the same values).
///
/// # Safety
/// `row`, `prev` and `next` hold at least `3 * (interior_end + 1)` bytes and `interior_end > 8`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rgb_interior_avx2(
    row: &[u8],
    prev: &[u8],
    next: &[u8],
    interior_end: usize,
    dx: &mut [f32],
    dy: &mut [f32],
) {
    use std::arch::x86_64::{
        __m128i, __m256, _CMP_GT_OQ, _CMP_LE_OQ, _mm_loadl_epi64, _mm_loadu_si128, _mm_or_si128,
        _mm_setr_epi8, _mm_shuffle_epi8, _mm_srli_si128, _mm256_add_ps, _mm256_blendv_ps,
        _mm256_cmp_ps, _mm256_cvtepi32_ps, _mm256_cvtepu8_epi32, _mm256_mul_ps, _mm256_storeu_ps,
        _mm256_sub_ps,
    };
    debug_assert!(interior_end > 8);
    debug_assert!(row.len().min(prev.len()).min(next.len()) >= 3 * (interior_end + 1));
    debug_assert!(dx.len().min(dy.len()) >= interior_end);
    // Bytes 0..16 and 16..24 of 8 RGB pixels to (red x8, green x8) and (blue x8); -1 is zero.
    let red_green_lo = _mm_setr_epi8(0, 3, 6, 9, 12, 15, -1, -1, 1, 4, 7, 10, 13, -1, -1, -1);
    let red_green_hi = _mm_setr_epi8(-1, -1, -1, -1, -1, -1, 2, 5, -1, -1, -1, -1, -1, 0, 3, 6);
    let blue_lo = _mm_setr_epi8(2, 5, 8, 11, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
    let blue_hi = _mm_setr_epi8(-1, -1, -1, -1, -1, 1, 4, 7, -1, -1, -1, -1, -1, -1, -1, -1);
    // SAFETY (whole body): every group read starts at byte 3 * (x - 1) or later with
    // x + 8 <= interior_end and spans 24 bytes: 3 * (x + 9) <= 3 * (interior_end + 1).
    let channels = |p: *const u8| -> [__m256; 3] {
        unsafe {
            let lo = _mm_loadu_si128(p as *const __m128i);
            let hi = _mm_loadl_epi64(p.add(16) as *const __m128i);
            let rg = _mm_or_si128(
                _mm_shuffle_epi8(lo, red_green_lo),
                _mm_shuffle_epi8(hi, red_green_hi),
            );
            let b = _mm_or_si128(_mm_shuffle_epi8(lo, blue_lo), _mm_shuffle_epi8(hi, blue_hi));
            [rg, _mm_srli_si128(rg, 8), b].map(|v| _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(v)))
        }
    };
    let mut x = 1;
    loop {
        let x0 = x.min(interior_end - 8);
        let (left, right, up, down) = unsafe {
            (
                channels(row.as_ptr().add(3 * (x0 - 1))),
                channels(row.as_ptr().add(3 * (x0 + 1))),
                channels(prev.as_ptr().add(3 * x0)),
                channels(next.as_ptr().add(3 * x0)),
            )
        };
        let grad = |c: usize| {
            let gx = _mm256_sub_ps(right[c], left[c]);
            let gy = _mm256_sub_ps(down[c], up[c]);
            (
                gx,
                gy,
                _mm256_add_ps(_mm256_mul_ps(gx, gx), _mm256_mul_ps(gy, gy)),
            )
        };
        let (r, g, b) = (grad(0), grad(1), grad(2));
        // As in the plane loop: red beats green only if strictly larger; blue wins ties.
        let pick_red = _mm256_cmp_ps::<_CMP_GT_OQ>(r.2, g.2);
        let cx = _mm256_blendv_ps(g.0, r.0, pick_red);
        let cy = _mm256_blendv_ps(g.1, r.1, pick_red);
        let cm = _mm256_blendv_ps(g.2, r.2, pick_red);
        let pick_blue = _mm256_cmp_ps::<_CMP_LE_OQ>(cm, b.2);
        unsafe {
            _mm256_storeu_ps(
                dx.as_mut_ptr().add(x0),
                _mm256_blendv_ps(cx, b.0, pick_blue),
            );
            _mm256_storeu_ps(
                dy.as_mut_ptr().add(x0),
                _mm256_blendv_ps(cy, b.1, pick_blue),
            );
        }
        if x0 + 8 >= interior_end {
            break;
        }
        x += 8;
    }
}

/// Coefficients of atan(t) ~ t * P(t^2) on [0, 1], fitted for this crate (max error 1.4e-7 rad,
/// against ~1.7e-4 rad for OpenCV's own polynomial; DESIGN section 6 asks for an exact atan2).
const ATAN_COEFFS: [f32; 8] = [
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
fn angle_0_2pi<const FMA: bool>(dx: f32, dy: f32) -> f32 {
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
        p = cpu::mul_add::<FMA>(p, s, c);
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
fn orientation_votes<const FMA: bool>(kernel: &BlockKernel, n: usize, s: &mut HogScratch) {
    #[cfg(target_arch = "x86_64")]
    if FMA && n % 8 == 0 {
        // SAFETY: the FMA build is only instantiated inside `block_grid_avx2` (AVX2 and FMA
        // checked).
        unsafe { orientation_votes_avx2(kernel, n, s) };
        return;
    }
    let bins = kernel.params.bins as i32;
    let scale = kernel.angle_scale;
    let (dx, dy) = (&s.dx[..n], &s.dy[..n]);
    let votes = &mut s.votes[..2 * n];
    let bin = &mut s.bin[..n];
    for x in 0..n {
        let (gx, gy) = (dx[x], dy[x]);
        let magnitude = cpu::mul_add::<FMA>(gx, gx, gy * gy).sqrt();
        let a = cpu::mul_add::<FMA>(angle_0_2pi::<FMA>(gx, gy), scale, -0.5);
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

/// [`orientation_votes`] for `n` a multiple of 8, with the same arithmetic in 8-lane
/// intrinsics: the compiler's own vectorisation of it leaves up to 15 pixels a row to scalar
/// code, which costs as much as the vector part at the pyramid's narrow levels.
#[cfg(target_arch = "x86_64")]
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

/// Where one row's votes go. Pixel `x = tile * step + phase` votes into block columns
/// `tile - k` (`k < reach`), at pixel offset `phase + k * step` inside the block. The row
/// histogram keeps, per tile and bin, the `reach * cells_x` (k, cell column) sums side by side,
/// padded to `tile_stride` floats, so that a pixel's two votes (bins b and b + 1) update one
/// contiguous run of `2 * tile_stride` floats: one 8-lane vector in the paper's layout, and one
/// store per pixel instead of one per tap. A block's own sums are gathered from its `reach`
/// tiles when its block row is finished: the vertical pass is linear, so that is done once per
/// block row rather than once per pixel row.
#[derive(Debug, Clone, Copy)]
struct TileLayout {
    step: usize,
    reach: usize,
    cells_x: usize,
    tile_stride: usize,
    /// `(bins + 1) * tile_stride`: bin `bins` takes the upper vote of the last bin, folded into
    /// bin 0 at the end.
    tile_len: usize,
    tiles: usize,
}

impl TileLayout {
    fn new(kernel: &BlockKernel, step_x: usize, used_w: usize) -> TileLayout {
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

    /// Per phase, the weight of each (k, cell column) lane (zero where there is no tap).
    fn phase_weights(&self, kernel: &BlockKernel, out: &mut Vec<f32>) {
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
fn horizontal_pass<const FMA: bool>(layout: &TileLayout, used_w: usize, s: &mut HogScratch) {
    #[cfg(target_arch = "x86_64")]
    if FMA && layout.tile_stride == 4 {
        // SAFETY: the FMA build of `block_grid_impl` is only instantiated inside
        // `block_grid_avx2`, which runs only on CPUs with AVX2 and FMA.
        unsafe { horizontal_pass_avx2(layout, used_w, s) };
        return;
    }
    // A known stride lets the compiler unroll the update.
    match layout.tile_stride {
        4 => horizontal_pass_stride::<FMA, 4>(layout, used_w, s),
        8 => horizontal_pass_stride::<FMA, 8>(layout, used_w, s),
        _ => horizontal_pass_stride::<FMA, 0>(layout, used_w, s),
    }
}

/// [`horizontal_pass`] for 4 lanes per bin (the paper's layout): a pixel's update is two
/// 4-lane fused multiply-adds, one per bin. Not one 8-lane update over both bins: that would
/// half-overlap the runs of neighbouring bins, and a load that half-overlaps a pending store
/// waits for it to retire.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn horizontal_pass_avx2(layout: &TileLayout, used_w: usize, s: &mut HogScratch) {
    use std::arch::x86_64::{_mm_fmadd_ps, _mm_loadu_ps, _mm_set1_ps, _mm_storeu_ps};
    const STRIDE: usize = 4;
    debug_assert_eq!(layout.tile_stride, STRIDE);
    let hist = &mut s.row_hist[..layout.tiles * layout.tile_len];
    hist.fill(0.0);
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
            // SAFETY: votes has 2 * used_w floats; bin[x] < bins, so the 8 floats from
            // `start` end at or before the end of tile x / step, inside `hist`.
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

/// [`horizontal_pass`] with `STRIDE` lanes per bin (0: read it at run time).
#[inline(always)]
fn horizontal_pass_stride<const FMA: bool, const STRIDE: usize>(
    layout: &TileLayout,
    used_w: usize,
    s: &mut HogScratch,
) {
    let stride = if STRIDE == 0 {
        layout.tile_stride
    } else {
        STRIDE
    };
    let hist = &mut s.row_hist[..layout.tiles * layout.tile_len];
    hist.fill(0.0);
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
                lower[i] = cpu::mul_add::<FMA>(vote_lower, weights[i], lower[i]);
                upper[i] = cpu::mul_add::<FMA>(vote_upper, weights[i], upper[i]);
            }
            tile_start += layout.tile_len;
        }
    }
}

/// Gathers each block of a finished block row from its tiles (see [`TileLayout`]) into
/// OpenCV's in-block order, folding bin `bins` into bin 0, and L2-Hys normalises it. Inlined
/// so that the AVX2 build of `block_grid` gets AVX2 normalisation.
#[inline(always)]
fn finish_block_row(
    slot: &[f32],
    layout: &TileLayout,
    cells: (usize, usize),
    bins: usize,
    padded_len: usize,
    out: &mut [f32],
) {
    // The paper's layout gets fixed-size loops.
    if bins == 9 && layout.tile_stride == 4 {
        finish_block_row_sized::<9, 4>(slot, layout, cells, bins, padded_len, out);
    } else {
        finish_block_row_sized::<0, 0>(slot, layout, cells, bins, padded_len, out);
    }
}

/// [`finish_block_row`] for `BINS` bins and `STRIDE` lanes (0: read them at run time).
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
        let block = &mut stored[..block_len];
        for cy in 0..cells_y {
            let plane = &slot[cy * plane_len..(cy + 1) * plane_len];
            // Block column `col` gets offset `phase + k * step` from tile `col + k`.
            for k in 0..layout.reach {
                let tile = &plane[(col + k) * tile_len..][..tile_len];
                for cx in 0..cells_x {
                    let lane = k * cells_x + cx;
                    let dst = &mut block[(cx * cells_y + cy) * bins..][..bins];
                    for (b, d) in dst.iter_mut().enumerate() {
                        *d += tile[b * stride + lane];
                    }
                    dst[0] += tile[bins * stride + lane];
                }
            }
        }
        l2_hys(stored, block_len);
    }
}

/// OpenCV's L2-Hys: scale by 1 / (||v|| + 0.1 * len), clip at 0.2, scale by 1 / (||v|| + 1e-3).
/// `block` may carry zero padding after its `len` features (zeros stay zeros).
#[inline(always)]
fn l2_hys(block: &mut [f32], len: usize) {
    let sum = sum_of_squares(block);
    let scale = 1.0 / (sum.sqrt() + L2HYS_FIRST_EPS_PER_FEATURE * len as f32);
    for v in block.iter_mut() {
        *v = (*v * scale).min(L2HYS_CLIP);
    }
    let scale = 1.0 / (sum_of_squares(block).sqrt() + L2HYS_SECOND_EPS);
    for v in block.iter_mut() {
        *v *= scale;
    }
}

/// Sum of squares with 8 partial sums (vectorisable).
#[inline(always)]
fn sum_of_squares(values: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let mut chunks = values.chunks_exact(8);
    for chunk in &mut chunks {
        for k in 0..8 {
            acc[k] += chunk[k] * chunk[k];
        }
    }
    let tail: f32 = chunks.remainder().iter().map(|v| v * v).sum();
    acc.iter().sum::<f32>() + tail
}

/// Descriptors of every window of an image, in OpenCV's `compute(img, winStride)` order.
#[derive(Debug, Clone, Serialize)]
pub struct HogDescriptors {
    pub window: (usize, usize),
    /// Top-left corner of each window, row-major.
    pub positions: Vec<(usize, usize)>,
    pub descriptor_len: usize,
    /// `positions.len() * descriptor_len` values, one descriptor after the other.
    pub values: Vec<f32>,
}

impl HogDescriptors {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    pub fn descriptor(&self, index: usize) -> &[f32] {
        &self.values[index * self.descriptor_len..(index + 1) * self.descriptor_len]
    }

    pub fn iter(&self) -> impl Iterator<Item = ((usize, usize), &[f32])> {
        self.positions
            .iter()
            .copied()
            .zip(self.values.chunks_exact(self.descriptor_len.max(1)))
    }
}

/// Dense HOG of a whole image: OpenCV's `HOGDescriptor::compute(img, winStride, padding=0)`.
pub fn compute(
    image: ImageRef<'_>,
    params: &HogParams,
    win_stride: (usize, usize),
) -> Result<HogDescriptors, VisionError> {
    compute_with(
        image,
        params,
        win_stride,
        &mut HogScratch::default(),
        &mut BlockGrid::default(),
    )
}

/// [`compute`] with caller-owned buffers.
pub fn compute_with(
    image: ImageRef<'_>,
    params: &HogParams,
    win_stride: (usize, usize),
    scratch: &mut HogScratch,
    grid: &mut BlockGrid,
) -> Result<HogDescriptors, VisionError> {
    if win_stride.0 == 0 || win_stride.1 == 0 {
        return Err(VisionError::WindowStride(win_stride.0, win_stride.1));
    }
    params.validate()?;
    let positions = params.window_positions(image.width(), image.height(), win_stride);
    let descriptor_len = params.descriptor_len();
    let mut values = Vec::with_capacity(positions.len() * descriptor_len);
    if !positions.is_empty() {
        block_grid(image, params, params.grid_step(win_stride), scratch, grid)?;
        let mut descriptor = Vec::with_capacity(descriptor_len);
        for &(x, y) in &positions {
            grid.window_descriptor(params, x, y, &mut descriptor);
            values.extend_from_slice(&descriptor);
        }
    }
    Ok(HogDescriptors {
        window: params.window,
        positions,
        descriptor_len,
        values,
    })
}

/// The HOG descriptor of an image that is exactly one window (e.g. a training crop).
pub fn window_descriptor(
    image: ImageRef<'_>,
    params: &HogParams,
    scratch: &mut HogScratch,
    grid: &mut BlockGrid,
    out: &mut Vec<f32>,
) -> Result<(), VisionError> {
    if (image.width(), image.height()) != params.window {
        return Err(VisionError::HogParams(format!(
            "image is {}x{} but the window is {}x{}",
            image.width(),
            image.height(),
            params.window.0,
            params.window.1
        )));
    }
    block_grid(image, params, params.block_stride, scratch, grid)?;
    grid.window_descriptor(params, 0, 0, out);
    Ok(())
}

/// `tagsight inspect hog`: the dense descriptors of an image file as JSON
/// `{"window":[w,h],"positions":[[x,y],...],"descriptors":[[...],...]}`, with the paper's block
/// layout and the given window, in OpenCV's `compute(img, (stride, stride))` order. Gray files
/// are used as gray, colour files as RGB (max-gradient channel).
pub fn inspect_json(
    image_path: &Path,
    window: (usize, usize),
    stride: usize,
) -> Result<String, VisionError> {
    let params = HogParams::with_window(window.0, window.1);
    params.validate()?;
    let image = LoadedImage::open(image_path)?;
    let descriptors = compute(image.view(), &params, (stride, stride))?;
    #[derive(Serialize)]
    struct Inspect<'a> {
        window: [usize; 2],
        positions: Vec<[usize; 2]>,
        descriptors: Vec<&'a [f32]>,
    }
    let out = Inspect {
        window: [window.0, window.1],
        positions: descriptors.positions.iter().map(|&(x, y)| [x, y]).collect(),
        descriptors: descriptors.iter().map(|(_, d)| d).collect(),
    };
    Ok(serde_json::to_string(&out).expect("serialising numbers cannot fail"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descriptor_sizes() {
        // (params, descriptor length): OpenCV getDescriptorSize() for the same layouts.
        let cases = [
            (HogParams::PAPER, 972),
            (HogParams::OPENCV_PEOPLE, 3780),
            (
                HogParams {
                    window: (48, 40),
                    block: (24, 16),
                    block_stride: (12, 8),
                    cell: (12, 8),
                    bins: 7,
                },
                336,
            ),
        ];
        for (params, len) in cases {
            params.validate().unwrap();
            assert_eq!(params.descriptor_len(), len, "{params:?}");
        }
    }

    #[test]
    fn rejects_layouts_opencv_rejects() {
        let bad = [
            HogParams {
                cell: (6, 8),
                ..HogParams::PAPER
            }, // block 16 is not whole cells of 6
            HogParams {
                window: (36, 80),
                ..HogParams::PAPER
            }, // (36 - 16) % 8 != 0
            HogParams {
                bins: 0,
                ..HogParams::PAPER
            },
            HogParams {
                window: (8, 80),
                ..HogParams::PAPER
            }, // block wider than the window
        ];
        for params in bad {
            assert!(params.validate().is_err(), "{params:?}");
        }
    }

    #[test]
    fn reflect_101_indices() {
        // OpenCV borderInterpolate(BORDER_REFLECT_101) by hand: gfedcb|abcdefgh|gfedcba.
        let cases = [
            (-1, 5, 1),
            (-2, 5, 2),
            (0, 5, 0),
            (4, 5, 4),
            (5, 5, 3),
            (6, 5, 2),
            (-1, 1, 0),
        ];
        for (i, len, expected) in cases {
            assert_eq!(reflect101(i, len), expected, "reflect101({i}, {len})");
        }
    }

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
                    angle_0_2pi::<false>(dx as f32, dy as f32),
                    angle_0_2pi::<true>(dx as f32, dy as f32),
                ] {
                    let mut diff = (f64::from(got) - exact).abs();
                    diff = diff.min(std::f64::consts::TAU - diff);
                    worst = worst.max(diff);
                }
            }
        }
        assert!(worst < 1e-6, "worst angle error {worst}");
    }

    #[test]
    fn kernel_weights_are_opencvs() {
        // Block 16, cell 8: column 0 votes only into cell 0 with bilinear weight 0.5625
        // ((0 + 0.5) / 8 - 0.5 = -0.4375, so 1 - 0.4375 goes to the cell inside) times the
        // Gaussian exp(-(0 - 8)^2 / 32); column 8 splits 0.4375 / 0.5625 with Gaussian 1.
        let kernel = BlockKernel::new(&HogParams::PAPER);
        let at = |offset: usize| -> Vec<(usize, f32)> {
            kernel
                .x_taps
                .iter()
                .filter(|t| t.offset == offset)
                .map(|t| (t.cell, t.weight))
                .collect()
        };
        let g0 = (-64.0f64 / 32.0).exp() as f32;
        assert_eq!(at(0).len(), 1);
        assert!((at(0)[0].1 - 0.5625 * g0).abs() < 1e-6);
        let mid = at(8);
        assert_eq!(mid.len(), 2);
        assert!((mid[0].1 - 0.4375).abs() < 1e-6 && (mid[1].1 - 0.5625).abs() < 1e-6);
        assert_eq!(kernel.y_taps[15], vec![(1, kernel.y_taps[15][0].1)]);
    }

    #[test]
    fn flat_image_has_zero_descriptor_and_vertical_edge_votes_one_bin() {
        let params = HogParams::PAPER;
        let flat = vec![128u8; 32 * 80];
        let d = compute(ImageRef::new(32, 80, 1, &flat).unwrap(), &params, (8, 8)).unwrap();
        assert_eq!(d.len(), 1);
        assert!(d.values.iter().all(|&v| v == 0.0));

        // A vertical step edge: gradient along +x, angle 0, which OpenCV splits half and half
        // between bin 8 (170 deg) and bin 0 (10 deg): a = 0 * 9 / pi - 0.5 = -0.5.
        let edge: Vec<u8> = (0..80)
            .flat_map(|_| (0..32).map(|x| if x < 12 { 0 } else { 200 }))
            .collect();
        let d = compute(ImageRef::new(32, 80, 1, &edge).unwrap(), &params, (8, 8)).unwrap();
        let block = &d.descriptor(0)[..36];
        for cell in block.chunks(9) {
            for (bin, &v) in cell.iter().enumerate() {
                if bin != 0 && bin != 8 {
                    assert_eq!(v, 0.0, "bin {bin}");
                }
            }
            assert!((cell[0] - cell[8]).abs() < 1e-6);
        }
        assert!(block[0] > 0.0);
    }

    #[test]
    fn rgb_ties_follow_opencvs_lane_and_tail_rules() {
        // 6x3 RGB: red has gradient (3, 4) and green (5, 0) at x = 2 and x = 4, both of
        // magnitude^2 25; blue is flat. Columns 0..4 are OpenCV's 4-lane loop, where the tie
        // goes to green; column 4 is its scalar tail, where red wins.
        let red_x = [0u8, 0, 0, 3, 3, 6];
        let green_x = [0u8, 0, 0, 5, 5, 10];
        let data: Vec<u8> = (0..3u8)
            .flat_map(|y| (0..6).flat_map(move |x| [red_x[x] + 2 * y, green_x[x], 0]))
            .collect();
        let image = ImageRef::new(6, 3, 3, &data).unwrap();
        let (mut dx, mut dy) = (vec![0.0; 6], vec![0.0; 6]);
        let mut planes = PlanarRows::default();
        planes.reset(6);
        gradient_row::<false>(image, 1, 6, &mut planes, &mut dx, &mut dy);
        assert_eq!((dx[2], dy[2]), (5.0, 0.0));
        assert_eq!((dx[4], dy[4]), (3.0, 4.0));
    }

    #[test]
    fn simd_rgb_gradient_breaks_ties_as_the_portable_one() {
        use rand::{Rng, SeedableRng};
        #[cfg(target_arch = "x86_64")]
        if !cpu::has_avx2_fma() {
            return;
        }
        #[cfg(not(target_arch = "x86_64"))]
        return;
        // Values 0..4 make equal channel magnitudes common; widths 9..41 cover every tail
        // length of the 8-pixel groups and of OpenCV's 4-lane loop.
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut planes = PlanarRows::default();
        for w in 9..41 {
            let data: Vec<u8> = (0..w * 4 * 3).map(|_| rng.gen_range(0..4)).collect();
            let image = ImageRef::new(w, 4, 3, &data).unwrap();
            planes.reset(w);
            for y in 0..4 {
                let mut portable = (vec![0.0; w], vec![0.0; w]);
                let mut simd = (vec![0.0; w], vec![0.0; w]);
                gradient_row::<false>(image, y, w, &mut planes, &mut portable.0, &mut portable.1);
                gradient_row::<true>(image, y, w, &mut planes, &mut simd.0, &mut simd.1);
                assert_eq!(portable, simd, "width {w} row {y}");
            }
        }
    }

    #[test]
    fn image_smaller_than_the_window_has_no_windows() {
        let data = vec![0u8; 20 * 20];
        let d = compute(
            ImageRef::new(20, 20, 1, &data).unwrap(),
            &HogParams::PAPER,
            (8, 8),
        );
        assert!(d.unwrap().is_empty());
    }

    #[test]
    fn simd_build_matches_the_portable_one_on_random_images() {
        use rand::{Rng, SeedableRng};
        #[cfg(target_arch = "x86_64")]
        if !cpu::has_avx2_fma() {
            return;
        }
        #[cfg(not(target_arch = "x86_64"))]
        return;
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
                    block_grid_impl::<false>(image, &kernel, step, &mut scratch, &mut portable);
                    // SAFETY: the CPU supports AVX2 and FMA (checked above).
                    #[cfg(target_arch = "x86_64")]
                    unsafe {
                        block_grid_avx2(image, &kernel, step, &mut scratch, &mut simd)
                    };
                    assert_eq!(simd.dims(), portable.dims());
                    let worst = portable
                        .values
                        .iter()
                        .zip(&simd.values)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0f32, f32::max);
                    assert!(worst < 1e-5, "{w}x{h}x{cn} {params:?} {step:?}: {worst}");
                }
            }
        }
    }
}
