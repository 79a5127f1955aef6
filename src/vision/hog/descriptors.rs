//! Window descriptors, OpenCV's `HOGDescriptor::compute` API, read off a [`BlockGrid`].

use serde::Serialize;

use super::{BlockGrid, HogParams, HogScratch, block_grid};
use crate::vision::error::VisionError;
use crate::vision::image::ImageRef;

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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn image_smaller_than_the_window_has_no_windows() {
        let data = vec![0u8; 20 * 20];
        let d = compute(
            ImageRef::new(20, 20, 1, &data).unwrap(),
            &HogParams::PAPER,
            (8, 8),
        );
        assert!(d.unwrap().is_empty());
    }
}
