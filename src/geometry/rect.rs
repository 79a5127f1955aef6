//! Axis-aligned pixel rectangles, shared by the region-of-search and detection code.

use serde::{Deserialize, Serialize};

/// A rectangle in image coordinates: `x, y` is the top-left pixel, `w, h` the size in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct PixelRect {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

impl PixelRect {
    pub const fn new(x: i32, y: i32, w: i32, h: i32) -> Self {
        Self { x, y, w, h }
    }

    pub fn is_empty(&self) -> bool {
        self.w <= 0 || self.h <= 0
    }

    pub fn area(&self) -> i64 {
        if self.is_empty() {
            0
        } else {
            i64::from(self.w) * i64::from(self.h)
        }
    }

    pub fn right(&self) -> i32 {
        self.x + self.w
    }

    pub fn bottom(&self) -> i32 {
        self.y + self.h
    }

    /// The overlap of two rectangles; empty (zero-sized) when they do not meet.
    pub fn intersect(&self, other: &PixelRect) -> PixelRect {
        let x = self.x.max(other.x);
        let y = self.y.max(other.y);
        let right = self.right().min(other.right());
        let bottom = self.bottom().min(other.bottom());
        if right <= x || bottom <= y {
            PixelRect::default()
        } else {
            PixelRect::new(x, y, right - x, bottom - y)
        }
    }

    /// The smallest rectangle holding both.
    pub fn bounding_union(&self, other: &PixelRect) -> PixelRect {
        let x = self.x.min(other.x);
        let y = self.y.min(other.y);
        PixelRect::new(
            x,
            y,
            self.right().max(other.right()) - x,
            self.bottom().max(other.bottom()) - y,
        )
    }

    /// Intersection over union, 0 when either rectangle is empty.
    pub fn iou(&self, other: &PixelRect) -> f64 {
        let inter = self.intersect(other).area();
        let union = self.area() + other.area() - inter;
        if union <= 0 {
            0.0
        } else {
            inter as f64 / union as f64
        }
    }

    /// Clips the rectangle to an image of `width x height` pixels.
    pub fn clip(&self, width: u32, height: u32) -> PixelRect {
        self.intersect(&PixelRect::new(0, 0, width as i32, height as i32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_of_known_overlaps() {
        let a = PixelRect::new(0, 0, 10, 10);
        // Half overlap: intersection 50, union 150.
        assert!((a.iou(&PixelRect::new(5, 0, 10, 10)) - 50.0 / 150.0).abs() < 1e-12);
        assert_eq!(a.iou(&a), 1.0);
        assert_eq!(a.iou(&PixelRect::new(20, 20, 5, 5)), 0.0);
    }

    #[test]
    fn the_bounding_union_holds_both() {
        let a = PixelRect::new(0, 5, 10, 10);
        let b = PixelRect::new(4, -2, 3, 30);
        assert_eq!(a.bounding_union(&b), PixelRect::new(0, -2, 10, 30));
        assert_eq!(b.bounding_union(&a), a.bounding_union(&b));
    }

    #[test]
    fn clip_to_image() {
        assert_eq!(
            PixelRect::new(-5, -5, 20, 20).clip(10, 8),
            PixelRect::new(0, 0, 10, 8)
        );
        assert!(PixelRect::new(50, 50, 5, 5).clip(10, 10).is_empty());
    }
}
