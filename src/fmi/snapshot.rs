//! Saved FMU states (`fmi2FMUstate`, `fmi3FMUState`) and their serialized framing.

use super::codec::{self, StateReader, StateWriter};
use super::host::ModelHost;
use super::instance::Face;
use super::v2::machine::Fmi2;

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

/// The owner tag of the FMI 2 face: the bare GUID, the format of every state these FMUs
/// have written through FMI 2.
pub const FMI2_TAG: &str = "";
/// The owner tag of the FMI 3 face, after the GUID.
pub const FMI3_TAG: &str = " (FMI 3)";

/// The face a tag names, for messages.
fn face_name(tag: &str) -> &'static str {
    if tag == FMI3_TAG { "FMI 3" } else { "FMI 2" }
}

/// Who wrote a frame, as its owner field says: the GUID and the face, for messages.
fn describe_owner(bytes: &[u8]) -> (String, &'static str) {
    let text = String::from_utf8_lossy(bytes);
    match text.strip_suffix(FMI3_TAG) {
        Some(guid) => (guid.to_string(), face_name(FMI3_TAG)),
        None => (text.into_owned(), face_name(FMI2_TAG)),
    }
}

/// Why a frame written for `found` is refused by `owner`, each side with its face.
fn wrong_owner(owner: Owner, found: &[u8]) -> String {
    let (guid, face) = describe_owner(found);
    let here = face_name(owner.tag);
    if guid == owner.guid {
        format!(
            "serialized state belongs to the {face} face of this model (GUID {guid}), not to \
             its {here} face"
        )
    } else {
        format!(
            "serialized state belongs to the model with GUID {guid} ({face}), not to the model \
             with GUID {} ({here})",
            owner.guid
        )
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
        return Err(wrong_owner(owner, found));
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

#[cfg(test)]
mod tests {
    use super::*;

    const GUID: &str = "{0a1b2c3d}";
    const FMI2: Owner<'static> = Owner {
        guid: GUID,
        tag: FMI2_TAG,
    };
    const FMI3: Owner<'static> = Owner {
        guid: GUID,
        tag: FMI3_TAG,
    };

    #[test]
    fn a_state_of_the_other_face_is_refused_naming_each_face_once() {
        let bytes = frame_with(FMI2, 0, |_| {});
        assert_eq!(
            unframe(FMI3, &bytes).unwrap_err(),
            "serialized state belongs to the FMI 2 face of this model (GUID {0a1b2c3d}), not to \
             its FMI 3 face"
        );
        let bytes = frame_with(FMI3, 0, |_| {});
        assert_eq!(
            unframe(FMI2, &bytes).unwrap_err(),
            "serialized state belongs to the FMI 3 face of this model (GUID {0a1b2c3d}), not to \
             its FMI 2 face"
        );
        assert!(unframe(FMI3, &bytes).is_ok());
    }

    #[test]
    fn a_state_of_another_model_is_refused_naming_both_guids() {
        let other = Owner {
            guid: "{ffff}",
            tag: FMI3_TAG,
        };
        let bytes = frame_with(other, 0, |_| {});
        assert_eq!(
            unframe(FMI2, &bytes).unwrap_err(),
            "serialized state belongs to the model with GUID {ffff} (FMI 3), not to the model \
             with GUID {0a1b2c3d} (FMI 2)"
        );
    }
}
