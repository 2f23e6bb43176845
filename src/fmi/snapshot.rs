//! Saved FMU states (`fmi2FMUstate`, `fmi3FMUState`) and their serialized framing.

use super::codec::{self, StateReader, StateWriter};
use super::fmi2_machine::Fmi2;
use super::host::ModelHost;
use super::instance::Face;

/// Tag in the first word of every FMI 2 [`Snapshot`], checked before a pointer is used as one.
pub const SNAPSHOT_MAGIC: u64 = 0x5354_4154_4553_4d43;

/// A saved FMU state of face `F`: the model and values, the time, what the face keeps, and
/// whose it is.
#[repr(C)]
pub struct Snapshot<F: Face = Fmi2> {
    pub(crate) magic: u64,
    pub(super) guid: String,
    pub(super) time: f64,
    pub(super) last_successful_time: f64,
    pub(super) host: Box<dyn ModelHost>,
    pub(super) face: F::Saved,
}

/// Whose a serialized state is, as its frame names it: the model's GUID followed by the
/// face's tag ([`Face::OWNER_TAG`]), kept as two parts so that sizing, writing and reading a
/// frame format nothing.
#[derive(Clone, Copy)]
pub struct Owner<'a> {
    pub guid: &'a str,
    pub tag: &'static str,
}

impl Owner<'_> {
    fn len(&self) -> usize {
        self.guid.len() + self.tag.len()
    }

    /// Whether `bytes` name this owner.
    fn is(&self, bytes: &[u8]) -> bool {
        bytes.len() == self.len()
            && bytes.starts_with(self.guid.as_bytes())
            && bytes.ends_with(self.tag.as_bytes())
    }
}

impl std::fmt::Display for Owner<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}{}", self.guid, self.tag)
    }
}

/// Bytes of the frame around a payload of `payload_len` bytes for `owner` (see [`codec`] for
/// the layout).
pub fn framed_len(owner: Owner, payload_len: usize) -> usize {
    codec::MAGIC.len() + 4 + 4 + owner.len() + 8 + payload_len + 8
}

/// Frames the payload that `write` writes, `payload_len` bytes, as serialized-state bytes of
/// `owner`, in one buffer of the exact size: the payload is counted first
/// ([`StateWriter::counter`]) so that the frame's length field comes before it and nothing is
/// copied or reallocated.
pub fn frame_with(
    owner: Owner,
    payload_len: usize,
    write: impl FnOnce(&mut StateWriter),
) -> Vec<u8> {
    let mut w = StateWriter::with_capacity(framed_len(owner, payload_len));
    w.bytes(codec::MAGIC);
    w.u32(codec::FORMAT_VERSION);
    w.u32(owner.len() as u32);
    w.bytes(owner.guid.as_bytes());
    w.bytes(owner.tag.as_bytes());
    w.u64(payload_len as u64);
    let start = w.len();
    write(&mut w);
    // The same state written twice must give the same length; a frame whose length field
    // lied would be refused on reading, so fail here, where the cause is.
    assert_eq!(
        w.len() - start,
        payload_len,
        "a state's payload changed length between counting and writing"
    );
    let mut bytes = w.into_bytes();
    let sum = codec::fnv1a64(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    bytes
}

/// The payload of `bytes` written by [`frame_with`] for `owner`, after checking every field of
/// the frame.
pub fn unframe<'a>(owner: Owner, bytes: &'a [u8]) -> Result<&'a [u8], String> {
    if bytes.len() < codec::MAGIC.len() + 8 {
        return Err(format!(
            "serialized state is too short ({} bytes)",
            bytes.len()
        ));
    }
    let (body, sum) = bytes.split_at(bytes.len() - 8);
    let mut r = StateReader::new(body);
    if r.take(codec::MAGIC.len())? != codec::MAGIC {
        return Err("these bytes are not a serialized state of this FMU".into());
    }
    let version = r.u32()?;
    if version != codec::FORMAT_VERSION {
        return Err(format!(
            "serialized state has format version {version}; this FMU reads version {}",
            codec::FORMAT_VERSION
        ));
    }
    let owner_len = r.u32()? as usize;
    let found = r.take(owner_len)?;
    if !owner.is(found) {
        return Err(format!(
            "serialized state belongs to the model with GUID {}, not {owner}",
            String::from_utf8_lossy(found),
        ));
    }
    let payload_len = r.u64()?;
    let payload = r.take(usize::try_from(payload_len).map_err(|_| "payload too long")?)?;
    r.finish()?;
    let expected = u64::from_le_bytes(sum.try_into().map_err(|_| "bad checksum field")?);
    if codec::fnv1a64(body) != expected {
        return Err("serialized state is corrupted (checksum mismatch)".into());
    }
    Ok(payload)
}
