//! The weight tables of one layout: each pixel's Gaussian x bilinear vote into its block's cells.

use super::params::HogParams;

/// One horizontal weight of a block: pixel column `offset` votes into cell column `cell`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Tap {
    pub(super) offset: usize,
    pub(super) cell: usize,
    pub(super) weight: f32,
}

/// Tables derived from the parameters: separable Gaussian x bilinear weights.
#[derive(Debug, Clone)]
pub(super) struct BlockKernel {
    pub(super) params: HogParams,
    pub(super) cells: (usize, usize),
    /// Horizontal taps, sorted by pixel offset.
    pub(super) x_taps: Vec<Tap>,
    /// For each block row offset, the cell rows it votes into with their weights.
    pub(super) y_taps: Vec<Vec<(usize, f32)>>,
    /// OpenCV's `angleScale` for unsigned gradients: bins / pi, rounded to f32.
    pub(super) angle_scale: f32,
}

impl BlockKernel {
    pub(super) fn new(params: &HogParams) -> BlockKernel {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
