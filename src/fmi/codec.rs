//! The serialized FMU state: a versioned, length-checked, checksummed byte format.
//!
//! Layout (little endian):
//! `MAGIC (8) | FORMAT_VERSION u32 | guid_len u32 | guid bytes | payload_len u64 | payload |
//! checksum u64` where the checksum is FNV-1a 64 over every byte before it. Bytes that fail
//! any check are rejected, never interpreted.

/// First bytes of every serialized state.
pub const MAGIC: &[u8; 8] = b"ASTSMCST";
/// Bumped whenever the payload layout of any model changes.
pub const FORMAT_VERSION: u32 = 1;

/// FNV-1a 64-bit hash: cheap, and enough to catch corruption (not an adversary).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h = Fnv1a64::default();
    h.write_bytes(bytes);
    h.0
}

/// [`fnv1a64`] fed piece by piece (also through `write!`): the hash so far is `.0`.
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a64(pub u64);

impl Default for Fnv1a64 {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a64 {
    pub fn write_bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

impl std::fmt::Write for Fnv1a64 {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.write_bytes(s.as_bytes());
        Ok(())
    }
}

/// Appends fields to a state payload; or, made by [`counter`](Self::counter), only counts
/// them (the size of a state without writing it: `fmi2SerializedFMUstateSize`, and the
/// capacity of the one buffer a serialization fills).
#[derive(Default, Debug)]
pub struct StateWriter {
    buf: Vec<u8>,
    /// `Some(n)`: counting only, `n` bytes so far.
    counted: Option<usize>,
}

impl StateWriter {
    pub fn new() -> Self {
        Self::default()
    }

    /// A writer whose first `n` bytes need no reallocation.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            buf: Vec::with_capacity(n),
            counted: None,
        }
    }

    /// A writer that keeps no bytes and counts them ([`len`](Self::len)).
    pub fn counter() -> Self {
        Self {
            buf: Vec::new(),
            counted: Some(0),
        }
    }

    fn put(&mut self, b: &[u8]) {
        match &mut self.counted {
            Some(n) => *n += b.len(),
            None => self.buf.extend_from_slice(b),
        }
    }

    pub fn f64(&mut self, x: f64) {
        self.put(&x.to_bits().to_le_bytes());
    }

    pub fn f64s(&mut self, xs: &[f64]) {
        self.u64(xs.len() as u64);
        for &x in xs {
            self.f64(x);
        }
    }

    pub fn u64(&mut self, x: u64) {
        self.put(&x.to_le_bytes());
    }

    pub fn u32(&mut self, x: u32) {
        self.put(&x.to_le_bytes());
    }

    pub fn bool(&mut self, x: bool) {
        self.put(&[u8::from(x)]);
    }

    pub fn bytes(&mut self, b: &[u8]) {
        self.put(b);
    }

    /// The bytes written (empty for a [`counter`](Self::counter)).
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Bytes written or counted so far.
    pub fn len(&self) -> usize {
        self.counted.unwrap_or(self.buf.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Reads fields back, failing (never panicking) on truncated input.
#[derive(Debug)]
pub struct StateReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> StateReader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    pub fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| {
                format!(
                    "serialized state is truncated: needed {n} bytes at offset {}, {} left",
                    self.pos,
                    self.buf.len() - self.pos
                )
            })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn array<const K: usize>(&mut self) -> Result<[u8; K], String> {
        let mut a = [0u8; K];
        a.copy_from_slice(self.take(K)?);
        Ok(a)
    }

    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array()?)))
    }

    /// Reads a length-prefixed list and checks its length is `expected`.
    pub fn f64s_into(&mut self, out: &mut [f64]) -> Result<(), String> {
        let n = self.u64()?;
        if n != out.len() as u64 {
            return Err(format!(
                "serialized state holds {n} values where {} are expected",
                out.len()
            ));
        }
        for x in out.iter_mut() {
            *x = self.f64()?;
        }
        Ok(())
    }

    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    pub fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    pub fn bool(&mut self) -> Result<bool, String> {
        match self.array::<1>()?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!(
                "serialized state holds {b} where a boolean is expected"
            )),
        }
    }

    /// Fails unless every byte has been read.
    pub fn finish(&self) -> Result<(), String> {
        if self.pos == self.buf.len() {
            Ok(())
        } else {
            Err(format!(
                "serialized state has {} unexpected trailing bytes",
                self.buf.len() - self.pos
            ))
        }
    }
}
