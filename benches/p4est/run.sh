#!/usr/bin/env bash
# Side by side, in one sitting: p4est 2.2 (build + face balance + ghost + lnodes, one rank) and
# mortonmesh's whole pipeline on the ~1e7-leaf board, alternately, ROUNDS times each.
# Needs Debian's libp4est-dev and libopenmpi-dev (apt-get install libp4est-dev libopenmpi-dev);
# not part of the crate's build, tests or CI. Usage: benches/p4est/run.sh [ROUNDS] [WORKDIR]
# Every run follows warm.c (2 GiB of huge pages touched and freed): on a VM that hands freed
# memory back to its host, fresh pages otherwise cost a host fault each (docs/BENCHMARKS.md).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
rounds=${1:-3}
work=${2:-${TMPDIR:-/tmp}/mm-p4est}
mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

mpicc -O2 -o "$work/p4est_bench" "$here/p4est_bench.c" -lp4est -lsc -lm
cc -O2 -o "$work/warm" "$here/warm.c"
(cd "$root" && cargo build --release --quiet)
mm="$root/target/release/mortonmesh"
board="$work/b1e7.geojson"
[ -f "$board" ] || "$mm" gen-board --size-log2 13 --components 6647 --seed 1 -o "$board"
"$mm" tree --balance none "$board" -o "$work/leaves.txt"

for r in $(seq "$rounds"); do
  echo "== round $r: p4est (degree 1), one rank"
  for k in 1 2; do "$work/warm"; "$work/p4est_bench" "$work/leaves.txt" 13 1 1; done
  for t in 1 2; do
    echo "== round $r: mortonmesh, $t thread(s)"
    "$work/warm"
    "$mm" bench "$board" --threads "$t" --repeat 3
  done
done
