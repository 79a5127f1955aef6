//! The layout of a HOG descriptor and the constraints OpenCV puts on it.

use serde::{Deserialize, Serialize};

use crate::vision::error::VisionError;

/// Window, block, block stride and cell sizes in pixels as `(width, height)`, and the number of
/// unsigned orientation bins over 0..180 degrees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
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
}
