//! Drawing on an RGB image: filled rectangles, thick lines, discs, rings and bitmap text. Just
//! enough for the report's figures; everything is clipped to the image.

use image::{Rgb, RgbImage};

use super::glyphs::{GLYPH_HEIGHT, GLYPH_WIDTH, glyph};

pub const BLACK: Rgb<u8> = Rgb([0, 0, 0]);
pub const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
pub const GRAY: Rgb<u8> = Rgb([150, 150, 150]);
pub const LIGHT_GRAY: Rgb<u8> = Rgb([225, 225, 225]);
pub const RED: Rgb<u8> = Rgb([215, 40, 40]);
pub const GREEN: Rgb<u8> = Rgb([20, 150, 50]);
pub const BLUE: Rgb<u8> = Rgb([40, 80, 210]);
pub const ORANGE: Rgb<u8> = Rgb([235, 140, 20]);
pub const PURPLE: Rgb<u8> = Rgb([140, 60, 170]);

pub struct Canvas {
    pub image: RgbImage,
}

impl Canvas {
    pub fn new(width: u32, height: u32, background: Rgb<u8>) -> Self {
        Self {
            image: RgbImage::from_pixel(width, height, background),
        }
    }

    pub fn from_image(image: RgbImage) -> Self {
        Self { image }
    }

    pub fn set(&mut self, x: i64, y: i64, colour: Rgb<u8>) {
        if x >= 0
            && y >= 0
            && x < i64::from(self.image.width())
            && y < i64::from(self.image.height())
        {
            self.image.put_pixel(x as u32, y as u32, colour);
        }
    }

    /// Pixels [x0, x1) x [y0, y1).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, colour: Rgb<u8>) {
        for y in y0.max(0)..y1.min(i64::from(self.image.height())) {
            for x in x0.max(0)..x1.min(i64::from(self.image.width())) {
                self.image.put_pixel(x as u32, y as u32, colour);
            }
        }
    }

    /// The outline of [x0, x1) x [y0, y1), `thickness` pixels inwards.
    pub fn stroke_rect(
        &mut self,
        x0: i64,
        y0: i64,
        x1: i64,
        y1: i64,
        thickness: i64,
        colour: Rgb<u8>,
    ) {
        self.fill_rect(x0, y0, x1, y0 + thickness, colour);
        self.fill_rect(x0, y1 - thickness, x1, y1, colour);
        self.fill_rect(x0, y0, x0 + thickness, y1, colour);
        self.fill_rect(x1 - thickness, y0, x1, y1, colour);
    }

    /// A disc of `radius` pixels centred at (x, y).
    pub fn disc(&mut self, x: f64, y: f64, radius: f64, colour: Rgb<u8>) {
        let r = radius.ceil() as i64;
        let (cx, cy) = (x.round() as i64, y.round() as i64);
        for dy in -r..=r {
            for dx in -r..=r {
                let (px, py) = ((cx + dx) as f64, (cy + dy) as f64);
                if (px - x).hypot(py - y) <= radius {
                    self.set(cx + dx, cy + dy, colour);
                }
            }
        }
    }

    /// A circle outline between radii `radius - width` and `radius`.
    pub fn ring(&mut self, x: f64, y: f64, radius: f64, width: f64, colour: Rgb<u8>) {
        let r = radius.ceil() as i64;
        let (cx, cy) = (x.round() as i64, y.round() as i64);
        for dy in -r..=r {
            for dx in -r..=r {
                let d = ((cx + dx) as f64 - x).hypot((cy + dy) as f64 - y);
                if d <= radius && d > radius - width {
                    self.set(cx + dx, cy + dy, colour);
                }
            }
        }
    }

    /// A line of `width` pixels from (x0, y0) to (x1, y1): discs stamped every half pixel.
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, width: f64, colour: Rgb<u8>) {
        let steps = ((x1 - x0).hypot(y1 - y0) * 2.0).ceil().max(1.0) as usize;
        let radius = (width / 2.0).max(0.5);
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            self.disc(x0 + t * (x1 - x0), y0 + t * (y1 - y0), radius, colour);
        }
    }

    /// Text with its top-left corner at (x, y), each font pixel `scale` pixels square.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: u32, colour: Rgb<u8>) {
        let s = i64::from(scale);
        for (i, c) in text.chars().enumerate() {
            let left = x + i as i64 * i64::from(GLYPH_WIDTH + 1) * s;
            for (row, bits) in glyph(c).iter().enumerate() {
                for col in 0..GLYPH_WIDTH {
                    if bits & (1 << (GLYPH_WIDTH - 1 - col)) != 0 {
                        let px = left + i64::from(col) * s;
                        let py = y + row as i64 * s;
                        self.fill_rect(px, py, px + s, py + s, colour);
                    }
                }
            }
        }
    }

    /// Width in pixels of `text` at `scale`.
    pub fn text_width(text: &str, scale: u32) -> i64 {
        let n = text.chars().count() as i64;
        (n * i64::from(GLYPH_WIDTH + 1) - 1).max(0) * i64::from(scale)
    }

    pub fn text_height(scale: u32) -> i64 {
        i64::from(GLYPH_HEIGHT * scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_land_where_asked_and_clip() {
        let mut canvas = Canvas::new(20, 10, WHITE);
        canvas.fill_rect(-5, -5, 3, 2, RED);
        assert_eq!(*canvas.image.get_pixel(0, 0), RED);
        assert_eq!(*canvas.image.get_pixel(2, 1), RED);
        assert_eq!(*canvas.image.get_pixel(3, 1), WHITE);
        canvas.line(0.0, 9.0, 19.0, 9.0, 1.0, BLUE);
        assert_eq!(*canvas.image.get_pixel(10, 9), BLUE);
        canvas.disc(15.0, 4.0, 2.0, GREEN);
        assert_eq!(*canvas.image.get_pixel(15, 4), GREEN);
        assert_eq!(*canvas.image.get_pixel(17, 4), GREEN);
        assert_eq!(*canvas.image.get_pixel(17, 6), WHITE);
        // "1" at scale 1 from (5, 1): its stem is column 2 of the glyph, rows 0..7.
        canvas.text(5, 1, "1", 1, BLACK);
        assert_eq!(*canvas.image.get_pixel(7, 4), BLACK);
        assert_eq!(Canvas::text_width("10", 2), 22);
    }
}
