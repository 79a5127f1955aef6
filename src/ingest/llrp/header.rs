//! The 10-byte LLRP message header: u16 reserved(3) | version(3) | type(10), u32 length
//! including the header, u32 message id.

use super::LlrpError;

pub const HEADER_LEN: usize = 10;
/// LLRP 1.0.1 is protocol version 1 in the header (version 2 is LLRP 1.1).
pub const LLRP_VERSION: u8 = 1;
const TYPE_MASK: u16 = 0x03FF;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageHeader {
    pub version: u8,
    pub message_type: u16,
    /// Whole message, header included.
    pub length: u32,
    pub message_id: u32,
}

impl MessageHeader {
    pub fn new(message_type: u16, body_len: usize, message_id: u32) -> Self {
        let length = u32::try_from(HEADER_LEN + body_len).unwrap_or(u32::MAX);
        Self {
            version: LLRP_VERSION,
            message_type,
            length,
            message_id,
        }
    }

    /// Reads and checks a header from the start of `bytes` (which may hold more).
    pub fn parse(bytes: &[u8]) -> Result<Self, LlrpError> {
        if bytes.len() < HEADER_LEN {
            return Err(LlrpError::Truncated {
                what: "message header",
                needed: HEADER_LEN,
                available: bytes.len(),
            });
        }
        let first = u16::from_be_bytes([bytes[0], bytes[1]]);
        let version = ((first >> 10) & 0x7) as u8;
        if version != LLRP_VERSION {
            return Err(LlrpError::UnsupportedVersion { version });
        }
        let length = u32::from_be_bytes([bytes[2], bytes[3], bytes[4], bytes[5]]);
        if (length as usize) < HEADER_LEN {
            return Err(LlrpError::BadLength {
                what: "message header",
                length: length as usize,
                minimum: HEADER_LEN,
            });
        }
        let message_id = u32::from_be_bytes([bytes[6], bytes[7], bytes[8], bytes[9]]);
        Ok(Self {
            version,
            message_type: first & TYPE_MASK,
            length,
            message_id,
        })
    }

    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let first = (u16::from(self.version & 0x7) << 10) | (self.message_type & TYPE_MASK);
        let mut out = [0u8; HEADER_LEN];
        out[0..2].copy_from_slice(&first.to_be_bytes());
        out[2..6].copy_from_slice(&self.length.to_be_bytes());
        out[6..10].copy_from_slice(&self.message_id.to_be_bytes());
        out
    }
}

/// A whole message: header and body.
pub(crate) fn frame(message_type: u16, message_id: u32, body: &[u8]) -> Vec<u8> {
    let header = MessageHeader::new(message_type, body.len(), message_id);
    let mut out = Vec::with_capacity(HEADER_LEN + body.len());
    out.extend_from_slice(&header.to_bytes());
    out.extend_from_slice(body);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_table() {
        let cases: [(&[u8], Result<MessageHeader, LlrpError>); 5] = [
            // KEEPALIVE (62) id 98: 0x0400 | 62 = 0x043E, length 10 (READERS.md layout).
            (
                &[0x04, 0x3E, 0, 0, 0, 10, 0, 0, 0, 98],
                Ok(MessageHeader {
                    version: 1,
                    message_type: 62,
                    length: 10,
                    message_id: 98,
                }),
            ),
            // Reserved bits set are ignored: 0xE43D is reserved 7, version 1, type 61.
            (
                &[0xE4, 0x3D, 0, 0, 0, 12, 0, 0, 0, 1],
                Ok(MessageHeader {
                    version: 1,
                    message_type: 61,
                    length: 12,
                    message_id: 1,
                }),
            ),
            // Version 2 (LLRP 1.1): 0x0800 | 61.
            (
                &[0x08, 0x3D, 0, 0, 0, 10, 0, 0, 0, 1],
                Err(LlrpError::UnsupportedVersion { version: 2 }),
            ),
            (
                &[0x04, 0x3D, 0, 0, 0, 9, 0, 0, 0, 1],
                Err(LlrpError::BadLength {
                    what: "message header",
                    length: 9,
                    minimum: 10,
                }),
            ),
            (
                &[0x04, 0x3D, 0, 0],
                Err(LlrpError::Truncated {
                    what: "message header",
                    needed: 10,
                    available: 4,
                }),
            ),
        ];
        for (bytes, expected) in cases {
            assert_eq!(MessageHeader::parse(bytes), expected, "{bytes:02X?}");
        }
    }

    #[test]
    fn header_round_trips() {
        let header = MessageHeader::new(1023, 90, 0xDEAD_BEEF);
        assert_eq!(header.length, 100);
        assert_eq!(MessageHeader::parse(&header.to_bytes()), Ok(header));
    }
}
