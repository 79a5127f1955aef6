//! LLRP's parameter encodings over byte slices: a bounds-checked reader, an iterator over the
//! TLV and TV parameters of a body, and a writer that nests TLVs.
//!
//! TLV: u16 = reserved(6) | type(10), u16 length including the 4-byte header, then the body.
//! TV: one byte `0x80 | type(7)` and a value whose size the type fixes. Custom: TLV 1023 with a
//! u32 vendor (IANA PEN) and a u32 subtype before its data.

use super::LlrpError;
use super::types::{PARAM_CUSTOM, tv_value_len};

pub(crate) const TLV_HEADER_LEN: usize = 4;
const TV_FLAG: u8 = 0x80;
const TLV_TYPE_MASK: u16 = 0x03FF;

/// A bounds-checked big-endian reader; `what` names the field for error messages.
#[derive(Debug, Clone)]
pub(crate) struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, pos: 0 }
    }

    pub(crate) fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    pub(crate) fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], LlrpError> {
        if self.remaining() < n {
            return Err(LlrpError::Truncated {
                what,
                needed: n,
                available: self.remaining(),
            });
        }
        let out = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], LlrpError> {
        let slice = self.take(N, what)?;
        let mut out = [0u8; N];
        out.copy_from_slice(slice);
        Ok(out)
    }

    pub(crate) fn u8(&mut self, what: &'static str) -> Result<u8, LlrpError> {
        Ok(self.array::<1>(what)?[0])
    }

    pub(crate) fn u16(&mut self, what: &'static str) -> Result<u16, LlrpError> {
        self.array(what).map(u16::from_be_bytes)
    }

    pub(crate) fn i16(&mut self, what: &'static str) -> Result<i16, LlrpError> {
        self.array(what).map(i16::from_be_bytes)
    }

    pub(crate) fn u32(&mut self, what: &'static str) -> Result<u32, LlrpError> {
        self.array(what).map(u32::from_be_bytes)
    }

    pub(crate) fn u64(&mut self, what: &'static str) -> Result<u64, LlrpError> {
        self.array(what).map(u64::from_be_bytes)
    }

    /// The rest of the bytes, consumed.
    pub(crate) fn rest(&mut self) -> &'a [u8] {
        let out = &self.bytes[self.pos..];
        self.pos = self.bytes.len();
        out
    }

    /// A u16 byte count followed by that many UTF-8 bytes (LLRP's utf8v).
    pub(crate) fn utf8v(&mut self, what: &'static str) -> Result<String, LlrpError> {
        let len = usize::from(self.u16(what)?);
        let bytes = self.take(len, what)?;
        String::from_utf8(bytes.to_vec()).map_err(|_| LlrpError::BadUtf8 { what })
    }
}

/// One parameter as it sits in a body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RawParam<'a> {
    Tv { tv_type: u8, value: &'a [u8] },
    Tlv { tlv_type: u16, body: &'a [u8] },
}

/// The parameters of a body, in order. After an error it yields nothing more: a parameter's
/// bad length leaves no way to find the next one.
#[derive(Debug, Clone)]
pub(crate) struct Params<'a> {
    cursor: Cursor<'a>,
    context: &'static str,
    failed: bool,
}

impl<'a> Params<'a> {
    /// `context` names the enclosing message or parameter for error messages.
    pub(crate) fn new(body: &'a [u8], context: &'static str) -> Self {
        Self {
            cursor: Cursor::new(body),
            context,
            failed: false,
        }
    }

    fn next_param(&mut self) -> Result<RawParam<'a>, LlrpError> {
        let first = self.cursor.u8("parameter header")?;
        if first & TV_FLAG != 0 {
            let tv_type = first & !TV_FLAG;
            let len = tv_value_len(tv_type).ok_or(LlrpError::UnknownTvParameter {
                tv_type,
                context: self.context,
            })?;
            let value = self.cursor.take(len, "TV parameter value")?;
            return Ok(RawParam::Tv { tv_type, value });
        }
        let second = self.cursor.u8("TLV parameter header")?;
        let tlv_type = u16::from_be_bytes([first, second]) & TLV_TYPE_MASK;
        let length = usize::from(self.cursor.u16("TLV parameter length")?);
        if length < TLV_HEADER_LEN {
            return Err(LlrpError::BadLength {
                what: "TLV parameter",
                length,
                minimum: TLV_HEADER_LEN,
            });
        }
        let body = self
            .cursor
            .take(length - TLV_HEADER_LEN, "TLV parameter body")?;
        Ok(RawParam::Tlv { tlv_type, body })
    }
}

impl<'a> Iterator for Params<'a> {
    type Item = Result<RawParam<'a>, LlrpError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.cursor.remaining() == 0 {
            return None;
        }
        let item = self.next_param();
        self.failed = item.is_err();
        Some(item)
    }
}

/// A vendor extension parameter's contents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CustomParam<'a> {
    pub vendor: u32,
    pub subtype: u32,
    pub data: &'a [u8],
}

impl<'a> CustomParam<'a> {
    pub(crate) fn parse(body: &'a [u8]) -> Result<Self, LlrpError> {
        let mut cursor = Cursor::new(body);
        let vendor = cursor.u32("custom parameter vendor")?;
        let subtype = cursor.u32("custom parameter subtype")?;
        Ok(Self {
            vendor,
            subtype,
            data: cursor.rest(),
        })
    }
}

/// A big-endian writer; TLVs get their length patched in when their body is written.
#[derive(Debug, Default, Clone)]
pub(crate) struct Writer {
    pub(crate) buf: Vec<u8>,
}

impl Writer {
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        Self {
            buf: Vec::with_capacity(capacity),
        }
    }

    pub(crate) fn u8(&mut self, value: u8) {
        self.buf.push(value);
    }

    pub(crate) fn u16(&mut self, value: u16) {
        self.buf.extend_from_slice(&value.to_be_bytes());
    }

    pub(crate) fn i16(&mut self, value: i16) {
        self.buf.extend_from_slice(&value.to_be_bytes());
    }

    pub(crate) fn u32(&mut self, value: u32) {
        self.buf.extend_from_slice(&value.to_be_bytes());
    }

    pub(crate) fn u64(&mut self, value: u64) {
        self.buf.extend_from_slice(&value.to_be_bytes());
    }

    pub(crate) fn bytes(&mut self, value: &[u8]) {
        self.buf.extend_from_slice(value);
    }

    /// A u16 byte count and the text. Text longer than 65535 bytes is cut at a char boundary.
    pub(crate) fn utf8v(&mut self, text: &str) {
        let mut end = text.len().min(usize::from(u16::MAX));
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        self.u16(end as u16);
        self.bytes(&text.as_bytes()[..end]);
    }

    pub(crate) fn tv(&mut self, tv_type: u8, value: &[u8]) {
        debug_assert_eq!(
            tv_value_len(tv_type),
            Some(value.len()),
            "TV {tv_type} size"
        );
        self.u8(TV_FLAG | tv_type);
        self.bytes(value);
    }

    /// A TLV whose body `write_body` writes. A body over 65531 bytes cannot be expressed in
    /// LLRP; the length saturates (no message this codec builds comes near).
    pub(crate) fn tlv(&mut self, tlv_type: u16, write_body: impl FnOnce(&mut Self)) {
        let start = self.buf.len();
        self.u16(tlv_type & TLV_TYPE_MASK);
        self.u16(0);
        write_body(self);
        let length = u16::try_from(self.buf.len() - start).unwrap_or(u16::MAX);
        self.buf[start + 2..start + 4].copy_from_slice(&length.to_be_bytes());
    }

    pub(crate) fn custom(&mut self, vendor: u32, subtype: u32, write_data: impl FnOnce(&mut Self)) {
        self.tlv(PARAM_CUSTOM, |w| {
            w.u32(vendor);
            w.u32(subtype);
            write_data(w);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_reads_tv_and_tlv_in_order() {
        // AntennaID (TV 1) = 3; an unknown TLV 999 with 2 body bytes; PeakRSSI (TV 6) = -60.
        let body = [
            0x81, 0x00, 0x03, 0x03, 0xE7, 0x00, 0x06, 0xAA, 0xBB, 0x86, 0xC4,
        ];
        let params: Vec<_> = Params::new(&body, "test")
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(
            params,
            vec![
                RawParam::Tv {
                    tv_type: 1,
                    value: &[0x00, 0x03]
                },
                RawParam::Tlv {
                    tlv_type: 999,
                    body: &[0xAA, 0xBB]
                },
                RawParam::Tv {
                    tv_type: 6,
                    value: &[0xC4]
                },
            ]
        );
    }

    #[test]
    fn params_report_errors_once_and_stop() {
        let cases: [(&[u8], LlrpError); 4] = [
            // TLV length 2 < 4.
            (
                &[0x00, 0xF0, 0x00, 0x02],
                LlrpError::BadLength {
                    what: "TLV parameter",
                    length: 2,
                    minimum: 4,
                },
            ),
            // TLV length 8 with 2 body bytes present.
            (
                &[0x00, 0xF0, 0x00, 0x08, 0x01, 0x02],
                LlrpError::Truncated {
                    what: "TLV parameter body",
                    needed: 4,
                    available: 2,
                },
            ),
            // TV 127 has no known size.
            (
                &[0xFF, 0x00],
                LlrpError::UnknownTvParameter {
                    tv_type: 127,
                    context: "test",
                },
            ),
            // FirstSeenTimestampUTC (TV 2) needs 8 bytes.
            (
                &[0x82, 0x00, 0x01],
                LlrpError::Truncated {
                    what: "TV parameter value",
                    needed: 8,
                    available: 2,
                },
            ),
        ];
        for (body, expected) in cases {
            let mut params = Params::new(body, "test");
            assert_eq!(params.next(), Some(Err(expected)));
            assert_eq!(params.next(), None);
        }
    }

    #[test]
    fn writer_patches_nested_tlv_lengths() {
        let mut w = Writer::default();
        w.tlv(177, |w| {
            w.u32(1);
            w.tlv(178, |w| w.u8(7));
        });
        // Outer: 4 header + 4 + inner (4 + 1) = 13 bytes; inner 5 bytes.
        assert_eq!(
            w.buf,
            vec![
                0x00, 0xB1, 0x00, 0x0D, 0, 0, 0, 1, 0x00, 0xB2, 0x00, 0x05, 7
            ]
        );
    }

    #[test]
    fn utf8v_round_trips_and_rejects_bad_bytes() {
        let mut w = Writer::default();
        w.utf8v("5.14.0.240");
        assert_eq!(Cursor::new(&w.buf).utf8v("firmware").unwrap(), "5.14.0.240");
        let bad = [0x00, 0x02, 0xFF, 0xFE];
        assert_eq!(
            Cursor::new(&bad).utf8v("firmware"),
            Err(LlrpError::BadUtf8 { what: "firmware" })
        );
    }
}
