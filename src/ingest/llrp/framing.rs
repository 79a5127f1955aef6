//! Cutting a TCP byte stream into whole LLRP messages.
//!
//! A TCP stream has no resynchronisation marker: once a header is bad (wrong version, length
//! below 10 or above the limit) nothing after it can be trusted, so the splitter reports the
//! error and keeps reporting it; the session then drops the connection and reconnects. A
//! message whose frame is sound but whose body does not decode spoils only itself.

use bytes::{Bytes, BytesMut};

use super::LlrpError;
use super::header::{HEADER_LEN, MessageHeader};

/// Default limit on one message: 1 MiB. A report of 1000 tags with every field is about
/// 60 KB and a reader's capabilities a few KB, while the header's u32 length could ask for 4 GB.
pub const DEFAULT_MAX_MESSAGE_LEN: usize = 1 << 20;

/// One whole message; `bytes` includes the header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub header: MessageHeader,
    pub bytes: Bytes,
}

impl Frame {
    pub fn body(&self) -> &[u8] {
        &self.bytes[HEADER_LEN..]
    }
}

/// Bytes in, whole messages out. Memory stays below the limit plus one read's worth: a
/// declared length is never allocated up front.
#[derive(Debug)]
pub struct FrameSplitter {
    buffer: BytesMut,
    max_message_len: usize,
    failed: Option<LlrpError>,
}

impl Default for FrameSplitter {
    fn default() -> Self {
        Self::new(DEFAULT_MAX_MESSAGE_LEN)
    }
}

impl FrameSplitter {
    pub fn new(max_message_len: usize) -> Self {
        Self {
            buffer: BytesMut::new(),
            max_message_len: max_message_len.max(HEADER_LEN),
            failed: None,
        }
    }

    /// Appends received bytes. After a framing error they are dropped.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.failed.is_none() {
            self.buffer.extend_from_slice(bytes);
        }
    }

    /// Bytes held that are not yet a whole message.
    pub fn buffered_len(&self) -> usize {
        self.buffer.len()
    }

    /// The next whole message, `Ok(None)` when more bytes are needed, or the framing error
    /// (again on every later call).
    pub fn next_frame(&mut self) -> Result<Option<Frame>, LlrpError> {
        if let Some(error) = &self.failed {
            return Err(error.clone());
        }
        if self.buffer.len() < HEADER_LEN {
            return Ok(None);
        }
        let header = match MessageHeader::parse(&self.buffer) {
            Ok(header) => header,
            Err(error) => return Err(self.fail(error)),
        };
        let length = header.length as usize;
        if length > self.max_message_len {
            return Err(self.fail(LlrpError::MessageTooLong {
                length,
                max: self.max_message_len,
            }));
        }
        if self.buffer.len() < length {
            return Ok(None);
        }
        let bytes = self.buffer.split_to(length).freeze();
        Ok(Some(Frame { header, bytes }))
    }

    fn fail(&mut self, error: LlrpError) -> LlrpError {
        self.buffer = BytesMut::new();
        self.failed = Some(error.clone());
        error
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::llrp::header::frame;

    fn keepalive(id: u32) -> Vec<u8> {
        frame(62, id, &[])
    }

    #[test]
    fn splits_messages_fed_in_any_chunks() {
        let mut stream = keepalive(1);
        stream.extend(frame(61, 2, &[1, 2, 3, 4, 5]));
        stream.extend(keepalive(3));
        for chunk_len in [1, 3, 7, stream.len()] {
            let mut splitter = FrameSplitter::default();
            let mut ids = Vec::new();
            for chunk in stream.chunks(chunk_len) {
                splitter.push(chunk);
                while let Some(frame) = splitter.next_frame().unwrap() {
                    ids.push((frame.header.message_id, frame.body().len()));
                }
            }
            assert_eq!(ids, vec![(1, 0), (2, 5), (3, 0)], "chunks of {chunk_len}");
            assert_eq!(splitter.buffered_len(), 0);
        }
    }

    #[test]
    fn oversized_length_is_fatal_without_allocating_it() {
        let mut splitter = FrameSplitter::new(1024);
        // A header claiming 4 GB.
        splitter.push(&[0x04, 0x3D, 0xFF, 0xFF, 0xFF, 0xFF, 0, 0, 0, 1]);
        let expected = LlrpError::MessageTooLong {
            length: 0xFFFF_FFFF,
            max: 1024,
        };
        assert_eq!(splitter.next_frame(), Err(expected.clone()));
        // It stays failed, and later bytes are not kept.
        splitter.push(&keepalive(2));
        assert_eq!(splitter.next_frame(), Err(expected));
        assert_eq!(splitter.buffered_len(), 0);
    }

    #[test]
    fn garbage_is_reported_cleanly() {
        let too_long = LlrpError::MessageTooLong {
            length: 0x5420_2F20,
            max: DEFAULT_MAX_MESSAGE_LEN,
        };
        let cases: [(&[u8], LlrpError); 3] = [
            // "GE" = 0x4745 carries version (0x4745 >> 10) & 7 = 1, so HTTP passes the version
            // check; its length "T / " = 0x54202F20 (1.4 GB) trips the limit.
            (b"GET / HTTP/1.1\r\n", too_long),
            (
                &[0x04, 0x3E, 0, 0, 0, 3, 0, 0, 0, 0],
                LlrpError::BadLength {
                    what: "message header",
                    length: 3,
                    minimum: 10,
                },
            ),
            (
                &[0x00, 0x3E, 0, 0, 0, 10, 0, 0, 0, 0],
                LlrpError::UnsupportedVersion { version: 0 },
            ),
        ];
        for (bytes, expected) in cases {
            let mut splitter = FrameSplitter::default();
            splitter.push(bytes);
            assert_eq!(splitter.next_frame(), Err(expected), "{bytes:02X?}");
        }
    }

    #[test]
    fn a_partial_message_waits_for_more() {
        let mut splitter = FrameSplitter::default();
        let message = frame(61, 9, &[0; 100]);
        splitter.push(&message[..50]);
        assert_eq!(splitter.next_frame(), Ok(None));
        assert_eq!(splitter.buffered_len(), 50);
        splitter.push(&message[50..]);
        assert_eq!(
            splitter.next_frame().unwrap().map(|f| f.header.message_id),
            Some(9)
        );
    }
}
