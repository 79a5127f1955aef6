//! The AVX2+FMA builds of the dense pass. Each kernel takes an [`Avx2Fma`] token, so only code
//! that has checked the CPU can call it; the token is all their `unsafe` entry points rely on
//! besides the bounds they check or that the HOG scratch guarantees.

mod gradient;
mod passes;
mod votes;

pub(super) use gradient::rgb_interior;
pub(super) use passes::{finish_block_row, horizontal_pass};
pub(super) use votes::orientation_votes;

use super::kernel::BlockKernel;
use super::{BlockGrid, HogScratch};
use crate::vision::cpu::Avx2Fma;
use crate::vision::image::ImageRef;

/// `block_grid_impl` compiled with AVX2 and FMA enabled, so that the generic loops use them
/// (and `mul_add` is one instruction).
pub(super) fn block_grid(
    cpu: Avx2Fma,
    image: ImageRef<'_>,
    kernel: &BlockKernel,
    step: (usize, usize),
    scratch: &mut HogScratch,
    grid: &mut BlockGrid,
) {
    // SAFETY: `cpu` proves that this CPU has AVX2 and FMA, the features the callee enables.
    unsafe { block_grid_avx2(cpu, image, kernel, step, scratch, grid) }
}

#[target_feature(enable = "avx2,fma")]
fn block_grid_avx2(
    cpu: Avx2Fma,
    image: ImageRef<'_>,
    kernel: &BlockKernel,
    step: (usize, usize),
    scratch: &mut HogScratch,
    grid: &mut BlockGrid,
) {
    super::block_grid_impl(cpu, image, kernel, step, scratch, grid);
}
