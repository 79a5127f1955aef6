//! Binary opening of the foreground mask.

/// Binary opening (erosion then dilation) with a `(2r+1)^2` square, in place; the image border
/// does not erode (pixels outside are ignored). Separable, with running counts: O(1) per pixel
/// whatever the radius.
pub(super) fn open_binary(
    mask: &mut [u8],
    scratch: &mut Vec<u8>,
    w: usize,
    h: usize,
    radius: usize,
) {
    if radius == 0 {
        return;
    }
    scratch.clear();
    scratch.resize(w * h, 0);
    let mut counts = vec![0u16; w];
    // Erosion: a pixel survives when its whole (clipped) window is set.
    filter_rows(mask, scratch, w, h, radius, true);
    filter_cols(scratch, mask, &mut counts, w, h, radius, true);
    // Dilation: a pixel is set when anything in its window is.
    filter_rows(mask, scratch, w, h, radius, false);
    filter_cols(scratch, mask, &mut counts, w, h, radius, false);
}

fn window_result(count: usize, len: usize, erode: bool) -> u8 {
    u8::from(if erode { count == len } else { count > 0 })
}

fn filter_rows(src: &[u8], dst: &mut [u8], w: usize, h: usize, radius: usize, erode: bool) {
    for row in 0..h {
        let line = &src[row * w..(row + 1) * w];
        let out = &mut dst[row * w..(row + 1) * w];
        let mut count: usize = line[..radius.min(w)].iter().map(|&m| usize::from(m)).sum();
        for col in 0..w {
            if col + radius < w {
                count += usize::from(line[col + radius]);
            }
            if col > radius {
                count -= usize::from(line[col - radius - 1]);
            }
            let len = (col + radius + 1).min(w) - col.saturating_sub(radius);
            out[col] = window_result(count, len, erode);
        }
    }
}

fn filter_cols(
    src: &[u8],
    dst: &mut [u8],
    counts: &mut [u16],
    w: usize,
    h: usize,
    radius: usize,
    erode: bool,
) {
    counts.fill(0);
    for row in 0..radius.min(h) {
        for (c, &m) in counts.iter_mut().zip(&src[row * w..(row + 1) * w]) {
            *c += u16::from(m);
        }
    }
    for row in 0..h {
        if row + radius < h {
            let add = &src[(row + radius) * w..(row + radius + 1) * w];
            for (c, &m) in counts.iter_mut().zip(add) {
                *c += u16::from(m);
            }
        }
        if row > radius {
            let remove = &src[(row - radius - 1) * w..(row - radius) * w];
            for (c, &m) in counts.iter_mut().zip(remove) {
                *c -= u16::from(m);
            }
        }
        let len = (row + radius + 1).min(h) - row.saturating_sub(radius);
        for (o, &c) in dst[row * w..(row + 1) * w].iter_mut().zip(counts.iter()) {
            *o = window_result(usize::from(c), len, erode);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opening_removes_specks_and_keeps_blocks() {
        // 6x5 mask: a 3x3 block and an isolated pixel.
        #[rustfmt::skip]
        let mut mask = vec![
            1, 1, 1, 0, 0, 0,
            1, 1, 1, 0, 0, 0,
            1, 1, 1, 0, 0, 0,
            0, 0, 0, 0, 1, 0,
            0, 0, 0, 0, 0, 0,
        ];
        let block = mask.clone();
        open_binary(&mut mask, &mut Vec::new(), 6, 5, 1);
        let mut expected = block;
        expected[3 * 6 + 4] = 0;
        assert_eq!(mask, expected);
    }

    #[test]
    fn running_count_opening_equals_the_definition() {
        // Oracle: erosion/dilation straight from the definition (min/max over the clipped
        // window), on a pseudo-random mask, radii 1 and 2.
        let (w, h) = (23, 17);
        let source: Vec<u8> = (0..w * h)
            .map(|i| u8::from((i * 7919 + i / 5) % 10 < 6))
            .collect();
        let window = |m: &[u8], r: usize, col: usize, row: usize, erode: bool| {
            let rows = row.saturating_sub(r)..(row + r + 1).min(h);
            let cols = col.saturating_sub(r)..(col + r + 1).min(w);
            let mut values = rows.flat_map(|y| cols.clone().map(move |x| m[y * w + x]));
            u8::from(if erode {
                values.all(|v| v != 0)
            } else {
                values.any(|v| v != 0)
            })
        };
        for radius in [1, 2] {
            let eroded: Vec<u8> = (0..w * h)
                .map(|i| window(&source, radius, i % w, i / w, true))
                .collect();
            let expected: Vec<u8> = (0..w * h)
                .map(|i| window(&eroded, radius, i % w, i / w, false))
                .collect();
            let mut mask = source.clone();
            open_binary(&mut mask, &mut Vec::new(), w, h, radius);
            assert_eq!(mask, expected, "radius {radius}");
        }
    }
}
