//! 8-bit images as the vision code sees them: gray or interleaved RGB, rows tightly packed.

use image::{DynamicImage, GrayImage, RgbImage};

use super::error::VisionError;
use crate::geometry::PixelRect;

/// A borrowed 8-bit image. Three-channel data is in RGB order (the `image` crate's), which matters
/// only where OpenCV breaks ties between channels (see `hog`).
#[derive(Debug, Clone, Copy)]
pub struct ImageRef<'a> {
    width: usize,
    height: usize,
    channels: usize,
    data: &'a [u8],
}

impl<'a> ImageRef<'a> {
    pub fn new(
        width: usize,
        height: usize,
        channels: usize,
        data: &'a [u8],
    ) -> Result<Self, VisionError> {
        if channels != 1 && channels != 3 {
            return Err(VisionError::Channels(channels));
        }
        let expected = width * height * channels;
        if data.len() != expected {
            return Err(VisionError::BufferSize {
                width,
                height,
                channels,
                expected,
                actual: data.len(),
            });
        }
        Ok(Self {
            width,
            height,
            channels,
            data,
        })
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    pub fn data(&self) -> &'a [u8] {
        self.data
    }

    /// Bytes of row `y`.
    pub fn row(&self, y: usize) -> &'a [u8] {
        let stride = self.width * self.channels;
        &self.data[y * stride..(y + 1) * stride]
    }

    /// The whole image as a rectangle.
    pub fn bounds(&self) -> PixelRect {
        PixelRect::new(0, 0, self.width as i32, self.height as i32)
    }
}

impl<'a> From<&'a GrayImage> for ImageRef<'a> {
    fn from(image: &'a GrayImage) -> Self {
        Self {
            width: image.width() as usize,
            height: image.height() as usize,
            channels: 1,
            data: image.as_raw(),
        }
    }
}

impl<'a> From<&'a RgbImage> for ImageRef<'a> {
    fn from(image: &'a RgbImage) -> Self {
        Self {
            width: image.width() as usize,
            height: image.height() as usize,
            channels: 3,
            data: image.as_raw(),
        }
    }
}

/// An owned image whose buffer is reused across frames (pyramid levels, region crops).
#[derive(Debug, Clone, Default)]
pub struct ImageBuf {
    width: usize,
    height: usize,
    channels: usize,
    data: Vec<u8>,
}

impl ImageBuf {
    /// Resizes the buffer for a `width x height x channels` image; keeps the allocation.
    pub fn reshape(&mut self, width: usize, height: usize, channels: usize) {
        self.width = width;
        self.height = height;
        self.channels = channels;
        self.data.resize(width * height * channels, 0);
    }

    pub fn view(&self) -> ImageRef<'_> {
        ImageRef {
            width: self.width,
            height: self.height,
            channels: self.channels,
            data: &self.data,
        }
    }

    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Copies `rect` (which must lie inside `source`) into this buffer.
    pub fn copy_from(&mut self, source: ImageRef<'_>, rect: PixelRect) {
        let (x, y) = (rect.x as usize, rect.y as usize);
        let (w, h) = (rect.w as usize, rect.h as usize);
        let cn = source.channels;
        self.reshape(w, h, cn);
        for row in 0..h {
            let src = &source.row(y + row)[x * cn..(x + w) * cn];
            self.data[row * w * cn..(row + 1) * w * cn].copy_from_slice(src);
        }
    }
}

/// An image loaded from disk: kept gray if the file is gray, otherwise converted to RGB.
#[derive(Debug, Clone)]
pub enum LoadedImage {
    Gray(GrayImage),
    Rgb(RgbImage),
}

impl LoadedImage {
    pub fn open(path: &std::path::Path) -> Result<Self, VisionError> {
        let decoded = image::open(path).map_err(|source| VisionError::ImageRead {
            path: path.display().to_string(),
            source,
        })?;
        Ok(match decoded {
            DynamicImage::ImageLuma8(gray) => Self::Gray(gray),
            other if !other.color().has_color() => Self::Gray(other.to_luma8()),
            other => Self::Rgb(other.to_rgb8()),
        })
    }

    pub fn view(&self) -> ImageRef<'_> {
        match self {
            Self::Gray(gray) => gray.into(),
            Self::Rgb(rgb) => rgb.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_wrong_buffer_sizes_and_channel_counts() {
        assert!(matches!(
            ImageRef::new(4, 2, 3, &[0; 23]),
            Err(VisionError::BufferSize { expected: 24, .. })
        ));
        assert!(matches!(
            ImageRef::new(1, 1, 2, &[0; 2]),
            Err(VisionError::Channels(2))
        ));
        assert_eq!(ImageRef::new(4, 2, 1, &[7; 8]).unwrap().row(1), &[7; 4]);
    }

    #[test]
    fn crop_copies_the_rectangle() {
        // 4x3 gray image with value = 10*y + x.
        let data: Vec<u8> = (0..3)
            .flat_map(|y| (0..4).map(move |x| 10 * y + x))
            .collect();
        let image = ImageRef::new(4, 3, 1, &data).unwrap();
        let mut crop = ImageBuf::default();
        crop.copy_from(image, PixelRect::new(1, 1, 2, 2));
        assert_eq!(crop.view().data(), &[11, 12, 21, 22]);
    }
}
