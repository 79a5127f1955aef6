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
    /// The horizontal pass's byte-shuffle groups (built only where they run).
    #[cfg(target_arch = "x86_64")]
    windows: Vec<WindowGroup>,
    /// Two horizontally resized rows in 8.8 fixed point, each with [`LINE_SLACK`] values after
    /// the row for the shuffle groups' whole-vector stores.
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

/// [`resize_linear_exact`] for one instruction set; with AVX2, the horizontal pass shuffles.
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
    // With AVX2, rows are resized by byte shuffles when they are at least a window long.
    #[cfg(target_arch = "x86_64")]
    let shuffle = isa
        .avx2_fma()
        .filter(|_| WindowGroup::build(cn, s, src.width() * cn));
    for line in &mut s.lines {
        line.resize(line_len + LINE_SLACK, 0);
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
                let line = &mut s.lines[slot];
                let src_row = src.row(row);
                let by_pixel = |line: &mut [u32]| {
                    let (left, right, weights) = (&s.x_left, &s.x_right, &s.x_table.weights);
                    let line = &mut line[..line_len];
                    if cn == 1 {
                        horizontal_line::<1>(src_row, left, right, weights, line);
                    } else {
                        horizontal_line::<3>(src_row, left, right, weights, line);
                    }
                };
                #[cfg(target_arch = "x86_64")]
                match shuffle {
                    Some(cpu) => x86_64::shuffled_line(cpu, src_row, &s.windows, line),
                    None => by_pixel(line),
                }
                #[cfg(not(target_arch = "x86_64"))]
                by_pixel(line);
                s.line_rows[slot] = row;
            }
        }
        let top = &s.lines[if s.line_rows[0] == rows[0] { 0 } else { 1 }][..line_len];
        let bottom = &s.lines[if s.line_rows[0] == rows[1] { 0 } else { 1 }][..line_len];
        let out_row = &mut out[dy * line_len..(dy + 1) * line_len];
        vertical_line(isa, top, bottom, wy, out_row);
    }
}

/// Values after a resized line that the shuffle groups may overwrite: a group stores 8 lanes
/// from its first value, so the last group, which may hold a single value, writes up to 7 past
/// the line's end.
const LINE_SLACK: usize = 8;

/// Up to 8 consecutive values of the horizontal pass whose (left, right) samples all lie in one
/// 16-byte window of the source row, so that a byte shuffle fetches them: gathers are slow on
/// many CPUs (on this project's AMD hosts they took two thirds of the resize's time).
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct WindowGroup {
    /// Per lane, the (left, right) weights; zero in lanes the group does not use.
    pub(super) weights: [i16; 16],
    /// Per lane, the window bytes of the (left, right) samples; `0x80` (zero) in unused lanes.
    pub(super) shuffle: [u8; 16],
    /// Byte offset of the window in the row: `base + 16 <= row length`.
    pub(super) base: u32,
    /// Index of the group's first value in the line.
    pub(super) start: u32,
}

#[cfg(target_arch = "x86_64")]
impl WindowGroup {
    /// Fills `s.windows` with groups covering every value of the line, in order, from the
    /// axis tables in `s`; false (no groups) when a row is shorter than one window.
    fn build(cn: usize, s: &mut ResizeScratch, row_len: usize) -> bool {
        s.windows.clear();
        if row_len < 16 {
            return false;
        }
        let total = s.x_left.len() * cn;
        let sample = |k: usize| {
            let (pixel, c) = (k / cn, k % cn);
            let w1 = s.x_table.weights[pixel];
            (s.x_left[pixel] + c, s.x_right[pixel] + c, w1)
        };
        let mut k = 0;
        while k < total {
            // Every single value fits: its samples are at most `cn` bytes apart, and a window
            // pulled back from the row's end still ends at it.
            let base = sample(k).0.min(row_len - 16);
            let mut group = WindowGroup {
                weights: [0; 16],
                shuffle: [0x80; 16],
                base: base as u32,
                start: k as u32,
            };
            let mut lanes = 0;
            while lanes < 8 && k + lanes < total {
                let (left, right, w1) = sample(k + lanes);
                // Upscaling can step back a pixel between values.
                if left < base || right >= base + 16 {
                    break;
                }
                group.shuffle[2 * lanes] = (left - base) as u8;
                group.shuffle[2 * lanes + 1] = (right - base) as u8;
                group.weights[2 * lanes] = (COEFF_ONE - w1) as i16;
                group.weights[2 * lanes + 1] = w1 as i16;
                lanes += 1;
            }
            s.windows.push(group);
            k += lanes;
        }
        true
    }
}

/// One source row of `CN` channels resized horizontally into 8.8 fixed point, pixel by pixel
/// (the portable build's pass; `CN` a constant so that the channel loop unrolls).
#[inline(always)]
fn horizontal_line<const CN: usize>(
    src: &[u8],
    left: &[usize],
    right: &[usize],
    weights: &[u32],
    line: &mut [u32],
) {
    let pixels = line.chunks_exact_mut(CN).zip(left).zip(right).zip(weights);
    for (((out, &l), &r), &w1) in pixels {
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
    fn shuffled_resize_matches_the_portable_one() {
        use rand::{Rng, SeedableRng};
        let Some(cpu) = Avx2Fma::detect() else {
            return;
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        // Odd sizes, tails shorter than a vector, upscaling (by a little and by a lot: values
        // step back within a pixel), one-pixel sources, rows shorter than one shuffle window
        // or exactly one, strong downscaling (groups of one or two values) and the exact
        // halving case.
        let cases = [
            (37, 23, 35, 21),
            (640, 480, 609, 457),
            (640, 480, 171, 128),
            (16, 9, 15, 8),
            (20, 6, 45, 13),
            (100, 10, 101, 11),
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
