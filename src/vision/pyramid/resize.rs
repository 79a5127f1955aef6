//! OpenCV's `INTER_LINEAR_EXACT` resize of 8-bit images, bit for bit.

use super::cv_round;
#[cfg(target_arch = "x86_64")]
use super::x86_64;
#[cfg(target_arch = "x86_64")]
use crate::vision::cpu::Avx2Fma;
use crate::vision::cpu::{Isa, Portable};
use crate::vision::image::{ImageBuf, ImageRef};

/// Fractional bits of OpenCV's `ufixedpoint16` resize coefficients.
const COEFF_BITS: u32 = 8;
const COEFF_ONE: u32 = 1 << COEFF_BITS;

/// Interpolation table of one axis: source index and 8-bit weights per destination index.
#[derive(Debug, Clone, Default)]
struct AxisTable {
    offsets: Vec<usize>,
    /// Weight of `src[offset + 1]`, out of 256; the left one is `256 - weight`.
    weights: Vec<u32>,
}

impl AxisTable {
    /// OpenCV's `interpolationLinear<uchar>::getCoeffs`: coordinates in double precision,
    /// weights rounded to 8 bits; destinations that map before the first or past the last
    /// source pixel copy that pixel. Inlined so that the AVX2 build rounds with SSE4.1
    /// instructions rather than libm calls.
    #[inline(always)]
    fn build(&mut self, src: usize, dst: usize) {
        let inv_scale = dst as f64 / src as f64;
        let scale = 1.0 / inv_scale;
        self.offsets.clear();
        self.weights.clear();
        for d in 0..dst {
            let position = scale * (d as f64 + 0.5) - 0.5;
            let first = position.floor();
            let (offset, weight) = if first >= 0.0 && src > 1 {
                let first = first as usize;
                if first < src - 1 {
                    let frac = position - first as f64;
                    (
                        first,
                        cv_round(frac * f64::from(COEFF_ONE)).clamp(0, 256) as u32,
                    )
                } else {
                    (src - 1, 0)
                }
            } else {
                (0, 0)
            };
            self.offsets.push(offset);
            self.weights.push(weight);
        }
    }
}

/// Buffers for [`resize_linear_exact`].
#[derive(Debug, Clone, Default)]
pub struct ResizeScratch {
    x_table: AxisTable,
    y_table: AxisTable,
    /// Per destination column: byte offsets of the left and right source pixels.
    x_left: Vec<usize>,
    x_right: Vec<usize>,
    /// Per output value (pixel x channel): byte offset of its left source sample, and the
    /// weights `w0 | w1 << 16` of that sample and the one `channels` bytes after it.
    value_offsets: Vec<i32>,
    value_weights: Vec<i32>,
    /// Leading output values (a multiple of 8) whose four source bytes from the left sample
    /// lie inside the row, so that one 32-bit gather fetches both samples.
    gather_values: usize,
    /// Two horizontally resized rows in 8.8 fixed point.
    lines: [Vec<u32>; 2],
    line_rows: [usize; 2],
}

/// `cv::resize(src, dst, size, 0, 0, INTER_LINEAR_EXACT)` for 8-bit gray or RGB, bit for bit:
/// the horizontal pass gives 8.8 fixed point, the vertical pass 16.16, rounded to nearest.
/// An exact halving is a 2x2 box average, as OpenCV substitutes INTER_AREA there.
pub fn resize_linear_exact(
    src: ImageRef<'_>,
    width: usize,
    height: usize,
    dst: &mut ImageBuf,
    scratch: &mut ResizeScratch,
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(cpu) = Avx2Fma::detect() {
        x86_64::resize(cpu, src, width, height, dst, scratch);
        return;
    }
    resize_impl(Portable, src, width, height, dst, scratch);
}

/// [`resize_linear_exact`] for one instruction set; with AVX2, the horizontal pass gathers.
#[inline(always)]
pub(super) fn resize_impl<I: Isa>(
    isa: I,
    src: ImageRef<'_>,
    width: usize,
    height: usize,
    dst: &mut ImageBuf,
    scratch: &mut ResizeScratch,
) {
    let cn = src.channels();
    dst.reshape(width, height, cn);
    if width == 0 || height == 0 {
        return;
    }
    if src.width() == width * 2 && src.height() == height * 2 {
        halve(src, dst);
        return;
    }
    let s = scratch;
    s.x_table.build(src.width(), width);
    s.y_table.build(src.height(), height);
    let last = src.width() - 1;
    s.x_left.clear();
    s.x_right.clear();
    for &offset in &s.x_table.offsets {
        s.x_left.push(offset * cn);
        s.x_right.push((offset + 1).min(last) * cn);
    }
    let line_len = width * cn;
    let row_len = src.width() * cn;
    s.value_offsets.clear();
    s.value_weights.clear();
    s.gather_values = line_len;
    for (k, (&left, &w1)) in s.x_left.iter().zip(&s.x_table.weights).enumerate() {
        for c in 0..cn {
            let offset = left + c;
            if offset + 4 > row_len && s.gather_values == line_len {
                s.gather_values = k * cn + c;
            }
            s.value_offsets.push(offset as i32);
            s.value_weights.push(((COEFF_ONE - w1) | (w1 << 16)) as i32);
        }
    }
    // Later values can still have earlier offsets (channels of a pixel that repeats the
    // previous one's source), so stop at the first unsafe one, rounded down to whole vectors.
    s.gather_values -= s.gather_values % 8;
    for line in &mut s.lines {
        line.resize(line_len, 0);
    }
    s.line_rows = [usize::MAX; 2];
    let out = dst.data_mut();
    for dy in 0..height {
        let y0 = s.y_table.offsets[dy];
        let wy = s.y_table.weights[dy];
        let rows = if wy == 0 { [y0, y0] } else { [y0, y0 + 1] };
        for &row in &rows {
            if !s.line_rows.contains(&row) {
                // Replace the line that is not the other needed row.
                let slot = if s.line_rows[0] == rows[0] || s.line_rows[0] == rows[1] {
                    1
                } else {
                    0
                };
                let (left, right, weights) = (&s.x_left, &s.x_right, &s.x_table.weights);
                let line = &mut s.lines[slot];
                let tables = GatherTables {
                    offsets: &s.value_offsets,
                    weights: &s.value_weights,
                    count: s.gather_values,
                };
                let src_row = src.row(row);
                if cn == 1 {
                    horizontal_line::<1, I>(isa, src_row, left, right, weights, &tables, line);
                } else {
                    horizontal_line::<3, I>(isa, src_row, left, right, weights, &tables, line);
                }
                s.line_rows[slot] = row;
            }
        }
        let top = &s.lines[if s.line_rows[0] == rows[0] { 0 } else { 1 }];
        let bottom = &s.lines[if s.line_rows[0] == rows[1] { 0 } else { 1 }];
        let out_row = &mut out[dy * line_len..(dy + 1) * line_len];
        vertical_line(isa, top, bottom, wy, out_row);
    }
}

/// Per-value tables for the AVX2 gathers; the `count` leading values may be gathered (their
/// 4-byte reads lie inside the row).
struct GatherTables<'a> {
    offsets: &'a [i32],
    weights: &'a [i32],
    count: usize,
}

/// One source row resized horizontally into 8.8 fixed point: with AVX2 the first
/// `tables.count` values by gathers, the rest pixel by pixel.
#[inline(always)]
fn horizontal_line<const CN: usize, I: Isa>(
    isa: I,
    src: &[u8],
    left: &[usize],
    right: &[usize],
    weights: &[u32],
    tables: &GatherTables<'_>,
    line: &mut [u32],
) {
    #[cfg(target_arch = "x86_64")]
    let first_pixel = match isa.avx2_fma() {
        Some(cpu) if tables.count > 0 => {
            let n = tables.count;
            // SAFETY: `src` is the row the tables were built for, and for their first `count`
            // values every gathered 4-byte read lies inside it (see `gather_values`).
            unsafe {
                x86_64::gather_line::<CN>(
                    cpu,
                    src,
                    &tables.offsets[..n],
                    &tables.weights[..n],
                    &mut line[..n],
                )
            };
            n / CN
        }
        _ => 0,
    };
    #[cfg(not(target_arch = "x86_64"))]
    let first_pixel = {
        let _ = isa;
        0
    };
    // Values of a pixel split by the vector boundary are recomputed here (same result).
    let pixels = line.chunks_exact_mut(CN).zip(left).zip(right).zip(weights);
    for (((out, &l), &r), &w1) in pixels.skip(first_pixel) {
        let w0 = COEFF_ONE - w1;
        for c in 0..CN {
            out[c] = u32::from(src[l + c]) * w0 + u32::from(src[r + c]) * w1;
        }
    }
}

/// Blends two 8.8 lines with an 8-bit weight and rounds the 16.16 result to 8 bits; with AVX2,
/// 32 values at a time.
#[inline(always)]
fn vertical_line<I: Isa>(isa: I, top: &[u32], bottom: &[u32], w1: u32, out: &mut [u8]) {
    #[cfg(target_arch = "x86_64")]
    let done = isa
        .avx2_fma()
        .map_or(0, |cpu| x86_64::vertical_line(cpu, top, bottom, w1, out));
    #[cfg(not(target_arch = "x86_64"))]
    let done = {
        let _ = isa;
        0
    };
    let w0 = COEFF_ONE - w1;
    const HALF: u32 = 1 << (2 * COEFF_BITS - 1);
    let rest = out[done..]
        .iter_mut()
        .zip(&top[done..])
        .zip(&bottom[done..]);
    for ((o, &a), &b) in rest {
        *o = ((a * w0 + b * w1 + HALF) >> (2 * COEFF_BITS)).min(255) as u8;
    }
}

/// 2x2 box average with rounding (OpenCV's `resizeAreaFast_` for an exact halving).
fn halve(src: ImageRef<'_>, dst: &mut ImageBuf) {
    let cn = src.channels();
    let (width, height) = (src.width() / 2, src.height() / 2);
    let out = dst.data_mut();
    for y in 0..height {
        let (r0, r1) = (src.row(2 * y), src.row(2 * y + 1));
        for x in 0..width {
            for c in 0..cn {
                let i = 2 * x * cn + c;
                let sum = u32::from(r0[i])
                    + u32::from(r0[i + cn])
                    + u32::from(r1[i])
                    + u32::from(r1[i + cn]);
                out[(y * width + x) * cn + c] = ((sum + 2) >> 2) as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_table_by_hand() {
        // 4 -> 3: scale 4/3; d = 0 maps to 0.1667 (offset 0, weight round(0.1667 * 256) = 43),
        // d = 1 to 1.5 (offset 1, weight 128), d = 2 to 2.8333 (offset 2, weight 213).
        let mut table = AxisTable::default();
        table.build(4, 3);
        assert_eq!(table.offsets, vec![0, 1, 2]);
        assert_eq!(table.weights, vec![43, 128, 213]);
        // Upscaling 2 -> 4: d = 0 maps to -0.25 (copy the first pixel), d = 3 to 1.25 (copy the
        // last).
        table.build(2, 4);
        assert_eq!(table.offsets, vec![0, 0, 0, 1]);
        assert_eq!(table.weights, vec![0, 64, 192, 0]);
    }

    #[test]
    fn halving_averages_with_rounding() {
        let data = [0u8, 1, 2, 3, 10, 11, 12, 14];
        let src = ImageRef::new(4, 2, 1, &data).unwrap();
        let mut dst = ImageBuf::default();
        resize_linear_exact(src, 2, 1, &mut dst, &mut ResizeScratch::default());
        // (0 + 1 + 10 + 11 + 2) >> 2 = 6, (2 + 3 + 12 + 14 + 2) >> 2 = 8.
        assert_eq!(dst.view().data(), &[6, 8]);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn gathered_resize_matches_the_portable_one() {
        use rand::{Rng, SeedableRng};
        let Some(cpu) = Avx2Fma::detect() else {
            return;
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        // Odd sizes, tails shorter than a vector, upscaling, one-pixel sources and the exact
        // halving case.
        let cases = [
            (37, 23, 35, 21),
            (640, 480, 609, 457),
            (33, 81, 32, 80),
            (5, 3, 9, 7),
            (1, 4, 1, 3),
            (120, 240, 40, 80),
            (64, 64, 32, 32),
        ];
        for (sw, sh, dw, dh) in cases {
            for cn in [1, 3] {
                let data: Vec<u8> = (0..sw * sh * cn).map(|_| rng.r#gen()).collect();
                let src = ImageRef::new(sw, sh, cn, &data).unwrap();
                let (mut fast, mut portable) = (ImageBuf::default(), ImageBuf::default());
                let mut scratch = ResizeScratch::default();
                x86_64::resize(cpu, src, dw, dh, &mut fast, &mut scratch);
                resize_impl(Portable, src, dw, dh, &mut portable, &mut scratch);
                assert_eq!(
                    fast.view().data(),
                    portable.view().data(),
                    "{sw}x{sh}x{cn} -> {dw}x{dh}"
                );
            }
        }
    }
}
