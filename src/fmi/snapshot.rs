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

/// Bytes of the frame around a payload of `payload_len` bytes for owner `guid` (see
/// [`codec`] for the layout).
pub fn framed_len(guid: &str, payload_len: usize) -> usize {
    codec::MAGIC.len() + 4 + 4 + guid.len() + 8 + payload_len + 8
}

/// Frames the payload that `write` writes, `payload_len` bytes, as serialized-state bytes of
/// owner `guid` (the owner the face writes, see [`Face::owner`]), in one buffer of the exact
/// size: the payload is counted first ([`StateWriter::counter`]) so that the frame's length
/// field comes before it and nothing is copied or reallocated.
pub fn frame_with(guid: &str, payload_len: usize, write: impl FnOnce(&mut StateWriter)) -> Vec<u8> {
    let mut w = StateWriter::with_capacity(framed_len(guid, payload_len));
    w.bytes(codec::MAGIC);
    w.u32(codec::FORMAT_VERSION);
    w.u32(guid.len() as u32);
    w.bytes(guid.as_bytes());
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

/// The payload of `bytes` written by [`frame_with`] for model `guid`, after checking every field
/// of the frame.
pub fn unframe<'a>(guid: &str, bytes: &'a [u8]) -> Result<&'a [u8], String> {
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
    let guid_len = r.u32()? as usize;
    let found = r.take(guid_len)?;
    if found != guid.as_bytes() {
        return Err(format!(
            "serialized state belongs to the model with GUID {}, not {}",
            String::from_utf8_lossy(found),
            guid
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
