//! Snapshots: the mutable state of a resolver (and of what is built on one, the controller) as
//! a flat run of `u64` words in a caller's buffer — saved without allocating, from inside a
//! running cycle, and restored exactly (a float is its bits), so a replay started from a
//! snapshot takes the very steps the original took.
//!
//! Only what changes from step to step is saved (a resolver's basis and pivot order, say);
//! settings and models are not: a restore goes into a value built from the same configuration.
//! A restore checks what it reads (indices in range, a basis a valid partition) and fails with
//! [`SnapshotError`] rather than build an impossible state.
use core::fmt;

use crate::Vector;

/// Why a snapshot could not be restored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SnapshotError {
    /// The words ended before the state did.
    Truncated,
    /// A word holds a value the state cannot take (an index out of range, say).
    Invalid,
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SnapshotError::Truncated => "the snapshot ends early",
            SnapshotError::Invalid => "the snapshot holds a value out of range",
        })
    }
}

/// Writes words into a fixed buffer; past its end it only counts ([`Words::overflowed`]).
#[derive(Debug)]
pub struct Words<'a> {
    buf: &'a mut [u64],
    len: usize,
    needed: usize,
}

impl<'a> Words<'a> {
    /// A writer at the start of `buf`.
    pub fn new(buf: &'a mut [u64]) -> Self {
        Self { buf, len: 0, needed: 0 }
    }

    /// One word.
    #[inline]
    pub fn put(&mut self, v: u64) {
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = v;
            self.len += 1;
        }
        self.needed += 1;
    }

    /// A float, as its bits.
    #[inline]
    pub fn put_f64(&mut self, v: f64) {
        self.put(v.to_bits());
    }

    /// Floats, as their bits.
    pub fn put_f64s(&mut self, v: &[f64]) {
        for x in v {
            self.put_f64(*x);
        }
    }

    /// An optional value: a presence word, then the value's words if present.
    pub fn put_option<T>(&mut self, v: Option<&T>, put: impl FnOnce(&mut Self, &T)) {
        self.put(v.is_some() as u64);
        if let Some(v) = v {
            put(self, v);
        }
    }

    /// Words written.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing was written.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether the buffer was too short (then [`Words::needed`] tells the size it needs).
    pub fn overflowed(&self) -> bool {
        self.needed > self.len
    }

    /// Words the state needed.
    pub fn needed(&self) -> usize {
        self.needed
    }
}

/// Reads words written by [`Words`].
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    buf: &'a [u64],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// A reader at the start of `buf`.
    pub fn new(buf: &'a [u64]) -> Self {
        Self { buf, pos: 0 }
    }

    /// The next word.
    #[inline]
    pub fn take(&mut self) -> Result<u64, SnapshotError> {
        let v = *self.buf.get(self.pos).ok_or(SnapshotError::Truncated)?;
        self.pos += 1;
        Ok(v)
    }

    /// The next word as a float.
    #[inline]
    pub fn take_f64(&mut self) -> Result<f64, SnapshotError> {
        self.take().map(f64::from_bits)
    }

    /// The next word as a flag (0 or 1).
    pub fn take_bool(&mut self) -> Result<bool, SnapshotError> {
        match self.take()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(SnapshotError::Invalid),
        }
    }

    /// The next word as an index below `bound`.
    pub fn take_below(&mut self, bound: usize) -> Result<usize, SnapshotError> {
        let v = self.take()?;
        if v < bound as u64 {
            Ok(v as usize)
        } else {
            Err(SnapshotError::Invalid)
        }
    }

    /// The next word as a `u32`.
    pub fn take_u32(&mut self) -> Result<u32, SnapshotError> {
        u32::try_from(self.take()?).map_err(|_| SnapshotError::Invalid)
    }

    /// Floats into `out`.
    pub fn take_f64s(&mut self, out: &mut [f64]) -> Result<(), SnapshotError> {
        for x in out {
            *x = self.take_f64()?;
        }
        Ok(())
    }

    /// An optional value written by [`Words::put_option`].
    pub fn take_option<T>(
        &mut self,
        take: impl FnOnce(&mut Self) -> Result<T, SnapshotError>,
    ) -> Result<Option<T>, SnapshotError> {
        if self.take_bool()? {
            take(self).map(Some)
        } else {
            Ok(None)
        }
    }
}

/// State that can be saved to words and restored from them.
pub trait Snapshot {
    /// Append the state to `w`.
    fn save(&self, w: &mut Words<'_>);
    /// Replace the state by the one `r` holds next (on an error the state is unspecified but
    /// valid; build a fresh value before trying again).
    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), SnapshotError>;
}

impl<const D: usize> Snapshot for Vector<D> {
    fn save(&self, w: &mut Words<'_>) {
        w.put_f64s(self.as_slice());
    }
    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), SnapshotError> {
        r.take_f64s(self.as_mut_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_round_trip_bit_for_bit_and_a_short_buffer_only_counts() {
        let mut buf = [0u64; 8];
        let mut w = Words::new(&mut buf);
        let v = Vector::<3>::new(-0.0, f64::NAN, f64::INFINITY);
        v.save(&mut w);
        w.put_option(Some(&7u64), |w, x| w.put(*x));
        w.put_option(None::<&u64>, |w, x| w.put(*x));
        assert_eq!((w.len(), w.overflowed()), (6, false));
        let mut r = Reader::new(&buf[..6]);
        let mut back = Vector::<3>::zeros();
        back.restore(&mut r).expect("restore");
        assert!(back.iter().zip(v.iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(r.take_option(|r| r.take()), Ok(Some(7)));
        assert_eq!(r.take_option(|r| r.take()), Ok(None));
        assert_eq!(r.take(), Err(SnapshotError::Truncated));

        let mut small = [0u64; 2];
        let mut w = Words::new(&mut small);
        v.save(&mut w);
        assert!(w.overflowed());
        assert_eq!((w.len(), w.needed()), (2, 3));
        assert_eq!(Reader::new(&[2]).take_bool(), Err(SnapshotError::Invalid));
        assert_eq!(Reader::new(&[5]).take_below(5), Err(SnapshotError::Invalid));
    }
}
