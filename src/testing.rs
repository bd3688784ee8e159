//! Helpers for the unit tests.

/// A xorshift generator: the same pseudo-random `u64`s on every run, without a crate.
pub(crate) fn xorshift(mut s: u64) -> impl FnMut() -> u64 {
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    }
}
