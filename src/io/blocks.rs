//! The large sections of a file (nodes, elements, data arrays) formatted in parallel: the
//! items are cut into blocks of a fixed size, so the bytes do not depend on the thread count;
//! a wave of blocks is formatted at once into buffers reused from wave to wave, and written
//! in order by the calling thread while the pool formats the next wave. (Token by token through a `BufWriter`, binary MSH ran at a quarter of the disk's
//! speed and ASCII at a seventh: docs/BENCHMARKS.md.)

use std::io::{self, Write};
use std::ops::Range;

use rayon::prelude::*;

/// Items per block: a megabyte or two of output, so that a block goes past the writer's
/// buffer (`BufWriter` copies smaller writes into its own first) and its task costs nothing.
pub(super) const BLOCK: usize = 1 << 16;

/// Blocks per wave: two for each of two threads; the two waves in flight hold about 16 MB.
const WAVE: usize = 4;

/// Writes items `0..n` to `w`, `format(range, buf)` appending the bytes of the items in
/// `range` to `buf`. A block starts at a multiple of [`BLOCK`]; a format that lays out lines
/// by item index (so many values to a line) needs only that to stay the same as in one pass.
pub(super) fn write_blocks<W: Write>(
    w: &mut W,
    n: usize,
    format: impl Fn(Range<usize>, &mut Vec<u8>) + Sync,
) -> io::Result<()> {
    let blocks = n.div_ceil(BLOCK);
    // The blocks of wave `k` into `bufs`, formatted in parallel.
    let fill = |k: usize, bufs: &mut Vec<Vec<u8>>| {
        let first = k * WAVE;
        bufs.resize_with(WAVE.min(blocks - first), Vec::new);
        bufs.par_iter_mut().enumerate().for_each(|(j, buf)| {
            buf.clear();
            let b = first + j;
            format(b * BLOCK..((b + 1) * BLOCK).min(n), buf);
        });
    };
    let waves = blocks.div_ceil(WAVE);
    let (mut ready, mut next) = (Vec::new(), Vec::new());
    if waves > 0 {
        fill(0, &mut ready);
    }
    for k in 0..waves {
        // This thread writes wave k while the pool formats wave k + 1 (`w` stays here).
        let mut written = Ok(());
        rayon::in_place_scope(|s| {
            if k + 1 < waves {
                let next = &mut next;
                let fill = &fill;
                s.spawn(move |_| fill(k + 1, next));
            }
            written = ready.iter().try_for_each(|buf| w.write_all(buf));
        });
        written?;
        std::mem::swap(&mut ready, &mut next);
    }
    Ok(())
}

/// `00`, `01`, ..., `99`.
const PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// Writes `v` in decimal at the start of `out` (at least 20 bytes); returns its length.
/// Four digits a step, as `itoa` does.
#[inline]
fn put_dec(out: &mut [u8], mut v: u64) -> usize {
    let n = v.checked_ilog10().map_or(1, |l| l as usize + 1);
    let mut end = n;
    let mut pair = |end: usize, d: u64| {
        let d = d as usize * 2;
        out[end - 2..end].copy_from_slice(&PAIRS[d..d + 2]);
    };
    while v >= 10_000 {
        let r = v % 10_000;
        v /= 10_000;
        pair(end, r % 100);
        pair(end - 2, r / 100);
        end -= 4;
    }
    if v >= 100 {
        pair(end, v % 100);
        v /= 100;
        end -= 2;
    }
    if v >= 10 {
        pair(end, v);
    } else {
        out[end - 1] = b'0' + v as u8;
    }
    n
}

/// The most values [`dec_line`] takes.
const LINE_VALUES: usize = 4;

/// Appends `v` in decimal.
#[inline]
pub(super) fn dec(buf: &mut Vec<u8>, v: u64) {
    let mut digits = [0u8; 20];
    let n = put_dec(&mut digits, v);
    append(buf, &digits, n);
}

/// Appends up to [`LINE_VALUES`] decimal values separated by spaces, then a newline: made
/// on the stack and appended in one copy.
#[inline]
pub(super) fn dec_line(buf: &mut Vec<u8>, values: &[u64]) {
    debug_assert!(values.len() <= LINE_VALUES);
    let mut line = [0u8; LINE_VALUES * 21];
    let mut at = 0;
    for (k, &v) in values.iter().take(LINE_VALUES).enumerate() {
        if k > 0 {
            line[at] = b' ';
            at += 1;
        }
        at += put_dec(&mut line[at..], v);
    }
    line[at] = b'\n';
    append(buf, &line, at + 1);
}

/// Appends `bytes[..n]`: the whole array and then a truncation, a copy of fixed size that
/// the compiler inlines (a copy of `n` bytes would be a call to `memcpy` per number).
#[inline]
fn append<const N: usize>(buf: &mut Vec<u8>, bytes: &[u8; N], n: usize) {
    let len = buf.len();
    buf.extend_from_slice(bytes);
    buf.truncate(len + n);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Numbers as `itoa` writes them, at every length.
    #[test]
    fn decimals_are_itoa_s() {
        let mut vs = vec![0, 1, 9, 10, 99, 100, 101, 999, 1000, u64::MAX, u64::MAX - 1];
        vs.extend((0..64).map(|b| 1u64 << b));
        vs.extend((1..20).map(|e| 10u64.pow(e) - 1));
        vs.extend((1..20).map(|e| 10u64.pow(e)));
        for v in vs {
            let mut buf = b"x".to_vec();
            dec(&mut buf, v);
            assert_eq!(&buf[1..], itoa::Buffer::new().format(v).as_bytes());
            let mut line = Vec::new();
            dec_line(&mut line, &[v, 7, v, 0]);
            assert_eq!(line, format!("{v} 7 {v} 0\n").into_bytes());
        }
    }

    /// Blocks in any thread count give the bytes of one sequential pass, at every size around
    /// the block and wave boundaries.
    #[test]
    fn blocks_write_what_one_pass_writes() {
        let line = |i: usize, buf: &mut Vec<u8>| dec_line(buf, &[i as u64, 3 * i as u64 + 1]);
        for n in [
            0,
            1,
            BLOCK - 1,
            BLOCK,
            BLOCK + 1,
            WAVE * BLOCK,
            WAVE * BLOCK + 7,
            3 * WAVE * BLOCK - 1,
        ] {
            let mut want = Vec::new();
            (0..n).for_each(|i| line(i, &mut want));
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut got = Vec::new();
                pool.install(|| {
                    write_blocks(&mut got, n, |r, buf| r.for_each(|i| line(i, buf))).unwrap()
                });
                assert!(got == want, "n = {n}, {threads} threads");
            }
        }
    }
}
