//! Where an uploaded PNG or JPEG ends, so that bytes after the image are refused rather than
//! kept and served back (a PNG with 20 MiB appended was accepted whole, #13).
//!
//! Only the container is walked (PNG chunks, JPEG markers); decoding stays in `vision::codec`.

const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
/// Length, type and CRC around each PNG chunk's data.
const PNG_CHUNK_OVERHEAD: usize = 12;

/// The length of the image at the start of `bytes`, if it is a complete PNG or JPEG.
pub fn encoded_len(bytes: &[u8]) -> Option<usize> {
    if bytes.starts_with(PNG_SIGNATURE) {
        png_len(bytes)
    } else if bytes.starts_with(&[0xFF, 0xD8]) {
        jpeg_len(bytes)
    } else {
        None
    }
}

fn png_len(bytes: &[u8]) -> Option<usize> {
    let mut at = PNG_SIGNATURE.len();
    loop {
        let length = u32::from_be_bytes(bytes.get(at..at + 4)?.try_into().ok()?) as usize;
        let kind = bytes.get(at + 4..at + 8)?;
        let end = at.checked_add(PNG_CHUNK_OVERHEAD)?.checked_add(length)?;
        if end > bytes.len() {
            return None;
        }
        if kind == b"IEND" {
            return Some(end);
        }
        at = end;
    }
}

/// Markers without a length field: TEM, RST0-7, SOI, EOI.
fn standalone(marker: u8) -> bool {
    marker == 0x01 || (0xD0..=0xD9).contains(&marker)
}

fn jpeg_len(bytes: &[u8]) -> Option<usize> {
    let mut at = 2;
    loop {
        // Fill bytes (0xFF runs) may precede a marker.
        if *bytes.get(at)? != 0xFF {
            return None;
        }
        while *bytes.get(at + 1)? == 0xFF {
            at += 1;
        }
        let marker = *bytes.get(at + 1)?;
        at += 2;
        match marker {
            0xD9 => return Some(at),
            m if standalone(m) => continue,
            _ => {}
        }
        let length = u16::from_be_bytes([*bytes.get(at)?, *bytes.get(at + 1)?]) as usize;
        if length < 2 {
            return None;
        }
        at = at.checked_add(length)?;
        if at > bytes.len() {
            return None;
        }
        if marker == 0xDA {
            // Entropy-coded data follows a scan header: it ends at the first marker that is
            // neither a stuffed 0xFF00 nor a restart marker.
            loop {
                let next = at + bytes.get(at..)?.iter().position(|&b| b == 0xFF)?;
                let after = *bytes.get(next + 1)?;
                if after == 0x00 || (0xD0..=0xD7).contains(&after) || after == 0xFF {
                    at = next + 1;
                    continue;
                }
                at = next;
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{ImageFormat, RgbImage};

    fn encoded(format: ImageFormat) -> Vec<u8> {
        let image = RgbImage::from_fn(37, 21, |x, y| {
            image::Rgb([(x * 7) as u8, (y * 11) as u8, 200])
        });
        let mut out = std::io::Cursor::new(Vec::new());
        image.write_to(&mut out, format).unwrap();
        out.into_inner()
    }

    #[test]
    fn complete_images_end_where_they_end() {
        for format in [ImageFormat::Png, ImageFormat::Jpeg] {
            let bytes = encoded(format);
            assert_eq!(encoded_len(&bytes), Some(bytes.len()), "{format:?}");
            let mut padded = bytes.clone();
            padded.extend_from_slice(&[0xFF, 0xD9, 0, 1, 2, 3]);
            assert_eq!(
                encoded_len(&padded),
                Some(bytes.len()),
                "{format:?} with a tail"
            );
        }
    }

    #[test]
    fn truncated_or_foreign_bytes_have_no_end() {
        for format in [ImageFormat::Png, ImageFormat::Jpeg] {
            let bytes = encoded(format);
            assert_eq!(encoded_len(&bytes[..bytes.len() - 3]), None, "{format:?}");
        }
        assert_eq!(encoded_len(b"GIF89a"), None);
        assert_eq!(encoded_len(b""), None);
    }
}
