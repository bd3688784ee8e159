//! The large sections of an MSH file (nodes, elements) formatted in parallel: the items are
//! cut into blocks of a fixed size, so the bytes do not depend on the thread count; a wave of
//! blocks is formatted at once into buffers reused from wave to wave, and written in order by
//! the calling thread while the pool formats the next wave. (Token by token through a
//! `BufWriter`, MSH was written at a third to a sixth of this VM's disk speed. VTU's arrays,
//! plainer, stay in one pass: in blocks they were no faster, docs/BENCHMARKS.md.)

use std::io::{self, Write};
use std::ops::Range;

use rayon::prelude::*;

/// Bytes per block, about: past the writer's buffer (a `BufWriter` of 1 MiB copies smaller
/// writes into itself first, larger ones go straight through), and far more work than a task.
const BLOCK_BYTES: usize = 2 << 20;

/// Blocks per wave: two for each of two threads; the two waves in flight hold about 16 MB.
/// A section of fewer blocks is formatted on the calling thread.
const WAVE: usize = 4;

/// Bytes per piece of a section formatted on the calling thread, about.
const SMALL_BYTES: usize = 32 << 10;

/// The buffers of [`Blocks::write`], kept across the sections of one file: a buffer that
/// grew for one section serves the next (fresh ones, mapped and unmapped each time, made a
/// batch of small boards a fifth slower).
#[derive(Default)]
pub(super) struct Blocks {
    ready: Vec<Vec<u8>>,
    next: Vec<Vec<u8>>,
}

impl Blocks {
    /// Writes items `0..n` to `w`, `format(range, buf)` appending the bytes of the items in
    /// `range` to `buf`, an item taking about `item_bytes` bytes (which sizes the blocks). A
    /// section of less than a wave is formatted on this thread.
    pub(super) fn write<W: Write>(
        &mut self,
        w: &mut W,
        n: usize,
        item_bytes: usize,
        format: impl Fn(Range<usize>, &mut Vec<u8>) + Sync,
    ) -> io::Result<()> {
        let block = (BLOCK_BYTES / item_bytes.max(1)).max(1);
        let blocks = n.div_ceil(block);
        let Blocks { ready, next } = self;
        if blocks < WAVE {
            // Less than a wave: on this thread, in pieces that a buffer of the heap holds
            // (a batch of small boards would otherwise fault in fresh pages for every file).
            let piece = (SMALL_BYTES / item_bytes.max(1)).max(1);
            ready.resize_with(1, Vec::new);
            let buf = &mut ready[0];
            for start in (0..n).step_by(piece) {
                buf.clear();
                format(start..(start + piece).min(n), buf);
                w.write_all(buf)?;
            }
            return Ok(());
        }
        // The blocks of wave `k` into `bufs`, formatted in parallel.
        let fill = |k: usize, bufs: &mut Vec<Vec<u8>>| {
            let first = k * WAVE;
            bufs.resize_with(WAVE.min(blocks - first), Vec::new);
            bufs.par_iter_mut().enumerate().for_each(|(j, buf)| {
                buf.clear();
                let b = first + j;
                format(b * block..((b + 1) * block).min(n), buf);
            });
        };
        let waves = blocks.div_ceil(WAVE);
        fill(0, ready);
        for k in 0..waves {
            // This thread writes wave k while the pool formats wave k + 1 (`w` stays here).
            let mut written = Ok(());
            rayon::in_place_scope(|s| {
                if k + 1 < waves {
                    let next = &mut *next;
                    let fill = &fill;
                    s.spawn(move |_| fill(k + 1, next));
                }
                written = ready.iter().try_for_each(|buf| w.write_all(buf));
            });
            written?;
            std::mem::swap(ready, next);
        }
        Ok(())
    }
}

/// Appends `v` in decimal.
#[inline]
fn dec(buf: &mut Vec<u8>, v: u64) {
    buf.extend_from_slice(itoa::Buffer::new().format(v).as_bytes());
}

/// Appends decimal values separated by spaces, then a newline.
#[inline]
pub(super) fn dec_line(buf: &mut Vec<u8>, values: &[u64]) {
    for (k, &v) in values.iter().enumerate() {
        if k > 0 {
            buf.push(b' ');
        }
        dec(buf, v);
    }
    buf.push(b'\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line as `format!` writes it.
    #[test]
    fn a_line_is_its_values_and_a_newline() {
        for v in [0, 9, 10, 12345, u64::MAX] {
            let mut line = b"x".to_vec();
            dec_line(&mut line, &[v, 7, v, 0]);
            assert_eq!(line, format!("x{v} 7 {v} 0\n").into_bytes());
        }
    }

    /// Blocks in any thread count give the bytes of one sequential pass, at every size around
    /// the block and wave boundaries.
    #[test]
    fn blocks_write_what_one_pass_writes() {
        let line = |i: usize, buf: &mut Vec<u8>| dec_line(buf, &[i as u64, 3 * i as u64 + 1]);
        // 16 bytes an item (about what the lines take): blocks of 2^17 items.
        let block = BLOCK_BYTES / 16;
        for n in [
            0,
            1,
            block - 1,
            block,
            block + 1,
            WAVE * block,
            WAVE * block + 7,
            3 * WAVE * block - 1,
        ] {
            let mut want = Vec::new();
            (0..n).for_each(|i| line(i, &mut want));
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let (mut got, mut blocks) = (Vec::new(), Blocks::default());
                pool.install(|| {
                    // Twice through the same buffers, as the sections of one file go.
                    for _ in 0..2 {
                        blocks
                            .write(&mut got, n, 16, |r, buf| r.for_each(|i| line(i, buf)))
                            .unwrap()
                    }
                });
                assert!(
                    got == [&want[..], &want[..]].concat(),
                    "n = {n}, {threads} threads"
                );
            }
        }
    }
}
