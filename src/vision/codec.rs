//! The image codec: uploaded frames (PNG or JPEG colour, 16-bit PNG depth) from their bytes.
//! Formats and sizes are checked from the header before any pixel is decoded, so an image that
//! claims a huge size (a decompression bomb) is refused cheaply.

use std::io::Cursor;

use image::codecs::png::PngDecoder;
use image::{ColorType, ImageDecoder, ImageFormat, ImageReader, Limits, RgbImage};

/// Decoding may allocate at most this much: a 4096 x 4096 RGB image, the largest camera size.
pub const MAX_DECODE_BYTES: u64 = 4096 * 4096 * 4;

#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum DecodeError {
    #[error("{field}: not a PNG or JPEG image")]
    UnsupportedFormat { field: &'static str },
    #[error(
        "{field}: the image is {width}x{height}, the camera's is {expected_width}x{expected_height}"
    )]
    WrongSize {
        field: &'static str,
        width: u32,
        height: u32,
        expected_width: u32,
        expected_height: u32,
    },
    #[error("depth: must be a 16-bit single-channel PNG, got {color}")]
    WrongDepthFormat { color: String },
    #[error("{field}: corrupt or truncated image: {message}")]
    Corrupt {
        field: &'static str,
        message: String,
    },
}

/// The format and size an encoded image declares in its header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageInfo {
    pub format: ImageFormat,
    pub width: u32,
    pub height: u32,
}

fn corrupt(field: &'static str) -> impl Fn(image::ImageError) -> DecodeError {
    move |e| DecodeError::Corrupt {
        field,
        message: e.to_string(),
    }
}

fn limits() -> Limits {
    let mut limits = Limits::default();
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    limits.max_image_width = Some(4096);
    limits.max_image_height = Some(4096);
    limits
}

/// Reads only the header of a PNG or JPEG.
pub fn probe(field: &'static str, bytes: &[u8]) -> Result<ImageInfo, DecodeError> {
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| DecodeError::Corrupt {
            field,
            message: e.to_string(),
        })?;
    let format = match reader.format() {
        Some(format @ (ImageFormat::Png | ImageFormat::Jpeg)) => format,
        _ => return Err(DecodeError::UnsupportedFormat { field }),
    };
    let (width, height) = reader.into_dimensions().map_err(corrupt(field))?;
    Ok(ImageInfo {
        format,
        width,
        height,
    })
}

fn check_size(
    field: &'static str,
    info: &ImageInfo,
    expected: (u32, u32),
) -> Result<(), DecodeError> {
    if (info.width, info.height) != expected {
        return Err(DecodeError::WrongSize {
            field,
            width: info.width,
            height: info.height,
            expected_width: expected.0,
            expected_height: expected.1,
        });
    }
    Ok(())
}

/// Decodes an RGB frame of exactly `expected` (width, height) pixels.
pub fn decode_rgb(bytes: &[u8], expected: (u32, u32)) -> Result<RgbImage, DecodeError> {
    let info = probe("rgb", bytes)?;
    check_size("rgb", &info, expected)?;
    let mut reader = ImageReader::with_format(Cursor::new(bytes), info.format);
    reader.limits(limits());
    Ok(reader.decode().map_err(corrupt("rgb"))?.into_rgb8())
}

/// Checks a depth PNG's header: 16-bit gray of exactly `expected` pixels.
pub fn check_depth(bytes: &[u8], expected: (u32, u32)) -> Result<(), DecodeError> {
    let info = probe("depth", bytes)?;
    if info.format != ImageFormat::Png {
        return Err(DecodeError::WrongDepthFormat {
            color: "a JPEG".into(),
        });
    }
    check_size("depth", &info, expected)?;
    let decoder = PngDecoder::new(Cursor::new(bytes)).map_err(corrupt("depth"))?;
    if decoder.color_type() != ColorType::L16 {
        return Err(DecodeError::WrongDepthFormat {
            color: format!("{:?}", decoder.color_type()),
        });
    }
    Ok(())
}

/// Decodes a 16-bit depth PNG of exactly `expected` pixels into raw units, row-major.
pub fn decode_depth(bytes: &[u8], expected: (u32, u32)) -> Result<Vec<u16>, DecodeError> {
    check_depth(bytes, expected)?;
    let mut reader = ImageReader::with_format(Cursor::new(bytes), ImageFormat::Png);
    reader.limits(limits());
    match reader.decode().map_err(corrupt("depth"))? {
        image::DynamicImage::ImageLuma16(depth) => Ok(depth.into_raw()),
        other => Err(DecodeError::WrongDepthFormat {
            color: format!("{:?}", other.color()),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, ImageBuffer, Luma};

    fn png(image: &image::DynamicImage) -> Vec<u8> {
        let mut bytes = Vec::new();
        image
            .write_to(&mut Cursor::new(&mut bytes), ImageFormat::Png)
            .unwrap();
        bytes
    }

    #[test]
    fn rgb_and_depth_round_trip() {
        let rgb = png(&image::DynamicImage::ImageRgb8(RgbImage::from_pixel(
            8,
            4,
            image::Rgb([1, 2, 3]),
        )));
        assert_eq!(
            decode_rgb(&rgb, (8, 4)).unwrap().get_pixel(7, 3).0,
            [1, 2, 3]
        );
        let depth: ImageBuffer<Luma<u16>, Vec<u16>> = ImageBuffer::from_pixel(8, 4, Luma([1234]));
        let depth = png(&image::DynamicImage::ImageLuma16(depth));
        assert_eq!(decode_depth(&depth, (8, 4)).unwrap()[31], 1234);
    }

    #[test]
    fn refusals() {
        let gray8 = png(&image::DynamicImage::ImageLuma8(GrayImage::new(8, 4)));
        assert!(matches!(
            decode_depth(&gray8, (8, 4)),
            Err(DecodeError::WrongDepthFormat { .. })
        ));
        assert!(matches!(
            decode_rgb(&gray8, (16, 4)),
            Err(DecodeError::WrongSize { width: 8, .. })
        ));
        assert_eq!(
            decode_rgb(b"GIF89a....", (8, 4)),
            Err(DecodeError::UnsupportedFormat { field: "rgb" })
        );
        let truncated = &gray8[..gray8.len() - 20];
        assert!(matches!(
            decode_rgb(truncated, (8, 4)),
            Err(DecodeError::Corrupt { .. })
        ));
    }

    #[test]
    fn a_claimed_huge_size_is_refused_from_the_header() {
        // a valid PNG header claiming 60000 x 60000 pixels, and no pixel data
        let mut header = png(&image::DynamicImage::ImageLuma8(GrayImage::new(1, 1)));
        header[16..20].copy_from_slice(&60_000u32.to_be_bytes());
        header[20..24].copy_from_slice(&60_000u32.to_be_bytes());
        let result = decode_rgb(&header, (640, 480));
        assert!(
            matches!(
                result,
                Err(DecodeError::WrongSize { .. }) | Err(DecodeError::Corrupt { .. })
            ),
            "{result:?}"
        );
    }
}
