//! Fallible allocation of the buffers whose size comes from the caller.
//!
//! Rust's ordinary allocation (`vec![x; n]`, `Vec::with_capacity`, nalgebra's
//! matrices, rustfft's plans) aborts the process when the allocator refuses
//! (e.g. under an address-space limit): an input that is merely large must be
//! an error instead. Two tools, used at every public entry point that allocates
//! O(N) (or image-sized) memory from a user size:
//!
//! * [`try_vec`] / [`try_with_capacity`]: the buffers the core owns, through
//!   `Vec::try_reserve_exact`;
//! * [`reserve`]: a probe of the call's peak working set (a conservative byte
//!   estimate, checked by the allocation-counting test of the crate) before
//!   the allocations the core does not control (nalgebra's matrices and SVDs,
//!   rustfft's plans and scratch). It reserves the bytes (address space only,
//!   no page is touched) and frees them at once.
//!
//! Either returns [`AllocError`] naming the argument whose size it is and the
//! bytes asked for; the bindings raise Python's `MemoryError`.

use thiserror::Error;

/// The allocator refused a buffer (or the size overflows `usize`).
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("{name}: cannot allocate {} (out of memory)", Bytes(*bytes))]
pub struct AllocError {
    /// The argument whose size sets the buffer's (`desired`, `current`, `n`, `image`, ...).
    pub name: &'static str,
    /// The bytes asked for (`usize::MAX` when the size overflows).
    pub bytes: usize,
}

impl AllocError {
    /// The argument the error is about.
    pub fn parameter(&self) -> Option<&'static str> {
        Some(self.name)
    }
}

/// A byte count for a message: `960000000 bytes (915.5 MiB)`.
struct Bytes(usize);

impl std::fmt::Display for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0 == usize::MAX {
            return write!(f, "more than {} bytes (the size overflows)", usize::MAX);
        }
        let b = self.0 as f64;
        let (v, unit) = if b >= (1u64 << 30) as f64 {
            (b / (1u64 << 30) as f64, "GiB")
        } else {
            (b / (1u64 << 20) as f64, "MiB")
        };
        write!(f, "{} bytes ({v:.1} {unit})", self.0)
    }
}

/// `n` elements of `T` in bytes (saturating: an overflow asks for `usize::MAX`).
pub fn bytes_of<T>(n: usize) -> usize {
    n.saturating_mul(std::mem::size_of::<T>())
}

/// `vec![value; n]`, or [`AllocError`] naming `name` when the allocator refuses.
pub fn try_vec<T: Clone>(n: usize, value: T, name: &'static str) -> Result<Vec<T>, AllocError> {
    let mut v = try_with_capacity(n, name)?;
    v.resize(n, value);
    Ok(v)
}

/// `Vec::with_capacity(n)`, or [`AllocError`] naming `name` when the allocator refuses.
pub fn try_with_capacity<T>(n: usize, name: &'static str) -> Result<Vec<T>, AllocError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| AllocError {
        name,
        bytes: bytes_of::<T>(n),
    })?;
    Ok(v)
}

/// `items` collected into a vector of exactly `n` elements reserved fallibly.
pub fn try_collect<T>(
    n: usize,
    items: impl IntoIterator<Item = T>,
    name: &'static str,
) -> Result<Vec<T>, AllocError> {
    let mut v = try_with_capacity(n, name)?;
    v.extend(items.into_iter().take(n));
    Ok(v)
}

/// Checks that `bytes` more can be allocated now: reserves them (address space,
/// no page touched) and frees them. Called with a call's peak working set before
/// the allocations the core does not make itself (nalgebra, rustfft), so a
/// refusal is an error here rather than an abort inside them.
pub fn reserve(name: &'static str, bytes: usize) -> Result<(), AllocError> {
    let _ = LARGEST.try_with(|l| l.set(l.get().max(bytes)));
    if !PROBE.with(|p| p.get()) {
        return Ok(());
    }
    let mut probe: Vec<u8> = Vec::new();
    probe
        .try_reserve_exact(bytes)
        .map_err(|_| AllocError { name, bytes })?;
    // keep the optimizer from eliding the allocation
    std::hint::black_box(probe.as_mut_ptr());
    Ok(())
}

thread_local! {
    static LARGEST: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    static PROBE: std::cell::Cell<bool> = const { std::cell::Cell::new(true) };
}

/// Whether [`reserve`] allocates its probe on this thread (default true); the
/// allocation-counting test turns it off so the probe does not count in the peak.
#[doc(hidden)]
pub fn set_probe(enabled: bool) {
    PROBE.with(|p| p.set(enabled));
}

/// The largest [`reserve`] of this thread since the last call (reset to 0): what the
/// allocation-counting test compares with the peak it measures.
#[doc(hidden)]
pub fn take_largest_reserve() -> usize {
    LARGEST.try_with(|l| l.replace(0)).unwrap_or(0)
}

/// [`reserve`] for `per_point` bytes per point of an `n`-point input.
pub fn reserve_points(name: &'static str, n: usize, per_point: usize) -> Result<(), AllocError> {
    reserve(name, n.saturating_mul(per_point))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed expectation fails the test
mod tests {
    use super::*;

    #[test]
    fn an_impossible_size_is_an_error_naming_the_argument() {
        let e = try_vec(usize::MAX / 8, 0.0f64, "desired").unwrap_err();
        assert_eq!(e.parameter(), Some("desired"));
        assert!(e.to_string().starts_with("desired: cannot allocate"), "{e}");
        let e = reserve_points("current", usize::MAX / 2, 16).unwrap_err();
        assert_eq!(e.bytes, usize::MAX);
        assert!(e.to_string().contains("overflows"), "{e}");
        assert!(reserve("n", 1 << 20).is_ok());
        assert_eq!(try_vec(3, 1u8, "n").unwrap(), vec![1, 1, 1]);
        assert_eq!(try_collect(2, [1, 2, 3], "n").unwrap(), vec![1, 2]);
    }
}
