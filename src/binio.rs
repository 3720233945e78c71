//! Bounded reading of versioned binary files (bed files now; checkpoints are meant to use it
//! too). Every read is checked against the bytes left, and a count read from the file is
//! checked against them *before* anything is allocated ([`Reader::count`]), so a corrupt or
//! hostile length can never allocate more than the file itself holds. Files end with an
//! FNV-1a checksum of everything before it ([`seal`], [`checked_body`]).
//!
//! A reader built on it is fuzzed by `tests/fuzz_inputs.rs` (mutations raw and re-sealed; see
//! FUZZING.md for adding a target).

/// FNV-1a (64 bit).
pub fn fnv1a(b: &[u8]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for &x in b {
        h = (h ^ x as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Appends the checksum of `b` to it.
pub fn seal(b: &mut Vec<u8>) {
    let sum = fnv1a(b);
    b.extend_from_slice(&sum.to_le_bytes());
}

/// The bytes before the trailing checksum, if the file is long enough and the checksum holds.
pub fn checked_body(b: &[u8]) -> Option<&[u8]> {
    let end = b.len().checked_sub(8)?;
    let stored = u64::from_le_bytes(b[end..].try_into().ok()?);
    (fnv1a(&b[..end]) == stored).then_some(&b[..end])
}

/// Little-endian appenders, the writing side of [`Reader`].
pub trait Writer {
    fn put_u8(&mut self, v: u8);
    fn put_u32(&mut self, v: u32);
    fn put_u64(&mut self, v: u64);
    fn put_f64(&mut self, v: f64);
    /// A length (u64) and the bytes; read back with [`Reader::bytes`].
    fn put_bytes(&mut self, b: &[u8]);
    fn put_vec3(&mut self, v: [f64; 3]) {
        for x in v {
            self.put_f64(x);
        }
    }
}

impl Writer for Vec<u8> {
    fn put_u8(&mut self, v: u8) {
        self.push(v);
    }
    fn put_u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_u64(&mut self, v: u64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_f64(&mut self, v: f64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_bytes(&mut self, b: &[u8]) {
        self.put_u64(b.len() as u64);
        self.extend_from_slice(b);
    }
}

/// A cursor over little-endian bytes; every method returns `None` past the end.
pub struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    pub fn new(b: &'a [u8]) -> Self {
        Reader { b, at: 0 }
    }
    /// Bytes not read yet.
    pub fn left(&self) -> usize {
        self.b.len() - self.at
    }
    pub fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.b.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }
    pub fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    pub fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    pub fn f64(&mut self) -> Option<f64> {
        Some(f64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    pub fn u8(&mut self) -> Option<u8> {
        Some(self.take(1)?[0])
    }
    /// Bytes written by [`Writer::put_bytes`].
    pub fn bytes(&mut self) -> Option<&'a [u8]> {
        let n = self.count(1)?;
        self.take(n)
    }
    pub fn vec3(&mut self) -> Option<[f64; 3]> {
        Some([self.f64()?, self.f64()?, self.f64()?])
    }
    /// A count of records of `record_bytes` each, read as a u64, accepted only if that many
    /// records fit in the bytes left (so `Vec::with_capacity(count)` is bounded by the file).
    pub fn count(&mut self, record_bytes: usize) -> Option<usize> {
        let n = self.u64()?;
        let need = n.checked_mul(record_bytes.max(1) as u64)?;
        (need <= self.left() as u64).then_some(n as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_beyond_the_file_are_refused_before_allocating() {
        let mut b = Vec::new();
        b.extend_from_slice(&3u64.to_le_bytes());
        b.extend_from_slice(&[0u8; 24]);
        assert_eq!(Reader::new(&b).count(8), Some(3));
        assert_eq!(Reader::new(&b).count(9), None);
        let huge = u64::MAX.to_le_bytes();
        assert_eq!(Reader::new(&huge).count(88), None);
        assert_eq!(Reader::new(&b[..4]).u64(), None);
    }

    #[test]
    fn a_sealed_file_verifies_and_any_flipped_bit_does_not() {
        let mut b = b"sandswim".to_vec();
        seal(&mut b);
        assert_eq!(checked_body(&b), Some(&b"sandswim"[..]));
        for i in 0..b.len() * 8 {
            let mut c = b.clone();
            c[i / 8] ^= 1 << (i % 8);
            assert_eq!(checked_body(&c), None, "bit {i}");
        }
        assert_eq!(checked_body(&b[..7]), None);
    }
}
