//! Checks that the lengths inside an MCAP record fit in the record, before the `mcap` crate
//! reserves what they claim: a flipped byte in a string's length would otherwise allocate up to
//! 4 GiB for a record of a few bytes.

use mcap::records::{op, Record};

/// A record's body, read front to back.
struct Cursor<'a> {
    body: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn skip(&mut self, n: u64, what: &str) -> Result<(), String> {
        let left = (self.body.len() - self.at) as u64;
        if n > left {
            return Err(format!(
                "its {what} needs {n} bytes but the record has {left} left"
            ));
        }
        self.at += n as usize;
        Ok(())
    }

    fn u32(&mut self, what: &str) -> Result<u64, String> {
        let start = self.at;
        self.skip(4, what)?;
        Ok(u32::from_le_bytes(self.body[start..self.at].try_into().expect("4 bytes")) as u64)
    }

    fn u64(&mut self, what: &str) -> Result<u64, String> {
        let start = self.at;
        self.skip(8, what)?;
        Ok(u64::from_le_bytes(
            self.body[start..self.at].try_into().expect("8 bytes"),
        ))
    }

    /// A u32 length and that many bytes (an MCAP string, bytes or array).
    fn prefixed(&mut self, what: &str) -> Result<(), String> {
        let n = self.u32(what)?;
        self.skip(n, what)
    }

    /// A `map<string, string>`: its byte length, then key and value strings within it.
    fn string_map(&mut self, what: &str) -> Result<(), String> {
        let n = self.u32(what)?;
        let start = self.at;
        self.skip(n, what)?;
        let mut inner = Cursor {
            body: &self.body[start..self.at],
            at: 0,
        };
        while inner.at < inner.body.len() {
            inner.prefixed(what)?;
            inner.prefixed(what)?;
        }
        Ok(())
    }
}

/// Parses a record as `mcap::parse_record` does, once its lengths are known to fit.
pub(crate) fn parse_record(opcode: u8, body: &[u8]) -> Result<Record<'_>, String> {
    check_lengths(opcode, body)?;
    mcap::parse_record(opcode, body).map_err(|e| e.to_string())
}

/// Checks the lengths inside every record of a run of records (a summary section) before a
/// parser that reserves what a length claims sees them.
pub(crate) fn check_records(mut bytes: &[u8]) -> Result<(), String> {
    while !bytes.is_empty() {
        if bytes.len() < 9 {
            return Err(format!("{} stray bytes after the last record", bytes.len()));
        }
        let opcode = bytes[0];
        let len = u64::from_le_bytes(bytes[1..9].try_into().expect("eight bytes"));
        let body = usize::try_from(len)
            .ok()
            .and_then(|n| bytes.get(9..9usize.checked_add(n)?))
            .ok_or_else(|| {
                format!("a record of opcode {opcode:#04x} claims {len} bytes past the section")
            })?;
        check_lengths(opcode, body)?;
        bytes = &bytes[9 + body.len()..];
    }
    Ok(())
}

fn check_lengths(opcode: u8, body: &[u8]) -> Result<(), String> {
    let mut c = Cursor { body, at: 0 };
    match opcode {
        op::HEADER => {
            c.prefixed("profile")?;
            c.prefixed("library")
        }
        op::SCHEMA => {
            c.skip(2, "id")?;
            c.prefixed("name")?;
            c.prefixed("encoding")?;
            c.prefixed("data")
        }
        op::CHANNEL => {
            c.skip(4, "ids")?;
            c.prefixed("topic")?;
            c.prefixed("message encoding")?;
            c.string_map("metadata")
        }
        op::CHUNK => {
            c.skip(28, "times, size and CRC")?;
            c.prefixed("compression")?;
            let n = c.u64("records length")?;
            c.skip(n, "records")
        }
        op::METADATA => {
            c.prefixed("name")?;
            c.string_map("metadata")
        }
        op::ATTACHMENT => {
            c.skip(16, "times")?;
            c.prefixed("name")?;
            c.prefixed("media type")?;
            let n = c.u64("data length")?;
            c.skip(n, "data")?;
            // mcap 0.26 slices the CRC off the end before checking it is there (a panic found
            // by fuzzing: fuzz/findings/)
            c.skip(4, "CRC")
        }
        // Fixed layouts, or (message) a payload that is the rest of the record.
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &str) -> Vec<u8> {
        let mut b = (s.len() as u32).to_le_bytes().to_vec();
        b.extend_from_slice(s.as_bytes());
        b
    }

    #[test]
    fn lengths_that_overrun_the_record_are_refused_before_parsing() {
        let mut header = string("gdamp");
        header.extend(string("gdamp-record"));
        assert!(parse_record(op::HEADER, &header).is_ok());
        let mut bad = header.clone();
        bad[3] = 0xff; // profile length 4 GiB
        let err = parse_record(op::HEADER, &bad).unwrap_err();
        assert!(err.contains("profile needs"), "{err}");

        let mut metadata = string("gdamp");
        let mut map = string("key");
        map.extend(string("value"));
        metadata.extend((map.len() as u32).to_le_bytes());
        metadata.extend(&map);
        assert!(parse_record(op::METADATA, &metadata).is_ok());
        let at = metadata.len() - map.len(); // the key's length, inside the map
        let mut bad = metadata.clone();
        bad[at + 2] = 0x40;
        assert!(parse_record(op::METADATA, &bad)
            .unwrap_err()
            .contains("metadata needs"));
    }
}
