//! The result of the dense pass: every block's normalised histogram, on a grid.

use super::params::HogParams;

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
    /// Shapes the grid for `dims` (columns, rows) blocks, keeping the allocation. The values
    /// are left as they were (not zeroed: that is a pass over the grid of its own): whoever
    /// fills the grid writes every float of every row, padding included.
    pub(crate) fn reset(
        &mut self,
        step: (usize, usize),
        (cols, rows): (usize, usize),
        block_len: usize,
        image_size: (usize, usize),
    ) {
        self.step = step;
        self.cols = cols;
        self.rows = rows;
        self.block_len = block_len;
        self.padded_len = padded_block_len(block_len);
        self.image_size = image_size;
        self.values.resize(cols * rows * self.padded_len, 0.0);
    }

    /// The stored (padded) blocks of grid row `row`, for filling in.
    pub(crate) fn row_mut(&mut self, row: usize) -> &mut [f32] {
        let len = self.cols * self.padded_len;
        &mut self.values[row * len..][..len]
    }

    /// All stored floats, padding included.
    #[cfg(test)]
    pub(super) fn values(&self) -> &[f32] {
        &self.values
    }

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
