//! Centred [-1, 0, 1] derivatives of one image row, with OpenCV's border and RGB channel rules.

#[cfg(target_arch = "x86_64")]
use super::x86_64;
use crate::vision::cpu::Isa;
use crate::vision::image::ImageRef;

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
#[inline(always)]
pub(super) fn gradient_row<I: Isa>(
    isa: I,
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
    if let Some(cpu) = isa.avx2_fma().filter(|_| interior_end > 16) {
        x86_64::rgb_interior(cpu, row, prev, next, interior_end, dx, dy);
    } else if interior_end > 1 {
        rgb_interior_planes(image, [y_prev, y, y_next], interior_end, planes, dx, dy);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = isa;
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
pub(super) fn rgb_interior_planes(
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

/// RGB rows split into three f32 planes, for the last three image rows used (slot = row % 3),
/// so the colour gradient reads contiguous floats.
#[derive(Debug, Clone, Default)]
pub(super) struct PlanarRows {
    width: usize,
    data: Vec<f32>,
    rows: [usize; 3],
}

impl PlanarRows {
    pub(super) fn reset(&mut self, width: usize) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::cpu::Portable;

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
        gradient_row(Portable, image, 1, 6, &mut planes, &mut dx, &mut dy);
        assert_eq!((dx[2], dy[2]), (5.0, 0.0));
        assert_eq!((dx[4], dy[4]), (3.0, 4.0));
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn simd_rgb_gradient_breaks_ties_as_the_portable_one() {
        use crate::vision::cpu::Avx2Fma;
        use rand::{Rng, SeedableRng};
        let Some(cpu) = Avx2Fma::detect() else {
            return;
        };
        // Values 0..4 make equal channel magnitudes common; widths 9..57 cover every tail
        // length of the 16-pixel groups and of OpenCV's 4-lane loop.
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut planes = PlanarRows::default();
        for w in 9..57 {
            let data: Vec<u8> = (0..w * 4 * 3).map(|_| rng.gen_range(0..4)).collect();
            let image = ImageRef::new(w, 4, 3, &data).unwrap();
            planes.reset(w);
            for y in 0..4 {
                let mut portable = (vec![0.0; w], vec![0.0; w]);
                let mut simd = (vec![0.0; w], vec![0.0; w]);
                let (dx, dy) = (&mut portable.0, &mut portable.1);
                gradient_row(Portable, image, y, w, &mut planes, dx, dy);
                gradient_row(cpu, image, y, w, &mut planes, &mut simd.0, &mut simd.1);
                assert_eq!(portable, simd, "width {w} row {y}");
            }
        }
    }
}
