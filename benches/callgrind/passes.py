#!/usr/bin/env python3
"""Instructions per pass of `mortonmesh bench`, counted by callgrind: noise-free, unlike the
clock on a shared 2-vCPU VM (docs/BENCHMARKS.md, "Instructions per pass").

Each executed instruction is charged to the outermost source file of this crate among its
inlined frames, so a rayon closure's work lands on the pass that wrote it (mesh/fill.rs,
mesh/links.rs, tree/balance.rs, ...). With --lines FILE, the instructions of that file's
passes are broken down by their innermost source line of the crate, per leaf.

Needs valgrind and binutils' addr2line; one thread (callgrind serialises threads anyway).
A 1e6-leaf board takes about ten seconds.

Usage: benches/callgrind/passes.py [--bin target/release/mortonmesh] [--lines mesh/fill.rs] INPUT
"""
import argparse
import collections
import os
import signal
import re
import subprocess
import tempfile


def run(binary, board):
    """Per instruction address of `binary`: instructions executed (other objects summed)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "callgrind.out")
        subprocess.run(["valgrind", "--tool=callgrind", "--dump-instr=yes",
                        "--callgrind-out-file=" + out, binary, "bench", board,
                        "--threads", "1", "--repeat", "1"], capture_output=True, check=True)
        cost, other = collections.Counter(), collections.Counter()
        objs, obj, last, skip = {}, None, 0, False
        for line in open(out):
            if line.startswith("calls="):
                skip = True  # the next cost line is the call's inclusive cost
                continue
            if line.startswith(("ob=", "cob=")):
                m = re.match(r"c?ob=\((\d+)\)(?: (.*))?", line.strip())
                if m.group(2):
                    objs[m.group(1)] = m.group(2)
                if line.startswith("ob="):
                    obj = objs.get(m.group(1))
                continue
            m = re.match(r"^(0x[0-9a-f]+|[+-]\d+|\*)\s+\S+\s+(\d+)", line)
            if not m:
                continue
            a = m.group(1)
            addr = int(a, 16) if a.startswith("0x") else last if a == "*" else last + int(a)
            last = addr
            if skip:
                skip = False
                continue
            if obj == binary:
                cost[addr] += int(m.group(2))
            else:
                other["(" + os.path.basename(obj or "?") + ")"] += int(m.group(2))
    return cost, other


def frames(binary, addrs):
    """Per address, its inlined frames' `file:line`, innermost first (addr2line -i)."""
    res = subprocess.run(["addr2line", "-i", "-a", "-e", binary] + [hex(a) for a in addrs],
                         capture_output=True, text=True, check=True).stdout.split("\n")
    out, cur = {}, None
    for line in res:
        if line.startswith("0x"):
            cur = int(line, 16)
            out[cur] = []
        elif line and cur is not None:
            out[cur].append(line.split(" ")[0])
    return out


def ours(frame):
    """The crate-relative path:line of a frame in this crate's src/, else None."""
    return frame.split("/src/", 1)[1] if "/src/" in frame and "/.cargo/" not in frame \
        and "/rustc/" not in frame else None


def main():
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `| head` is fine
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("input")
    p.add_argument("--bin", default="target/release/mortonmesh")
    p.add_argument("--lines", help="break this source file's instructions down by line")
    args = p.parse_args()
    binary = os.path.realpath(args.bin)
    leaves = int(__import__("json").loads(subprocess.run(
        [binary, "bench", args.input, "--threads", "1", "--json"],
        capture_output=True, text=True, check=True).stdout)["leaves"])
    cost, other = run(binary, args.input)
    fr = frames(binary, sorted(cost))
    by_file, by_line = collections.Counter(other), collections.Counter()
    for a, c in cost.items():
        mine = [f for f in (ours(x) for x in fr.get(a, [])) if f]
        owner = mine[-1].split(":")[0] if mine else "(std and dependencies)"
        by_file[owner] += c
        if args.lines and owner == args.lines:
            known = [f for f in mine if not f.endswith(":?")]
            by_line[known[0] if known else owner + ":?"] += c
    total = sum(by_file.values())
    print(f"{args.input}: {leaves} leaves, {total / 1e6:.1f} M instructions "
          f"({total / leaves:.0f} per leaf)")
    for k, v in by_file.most_common(24):
        print(f"{v / 1e6:9.1f} M {v / leaves:6.0f}/leaf  {k}")
    if args.lines:
        print(f"\n{args.lines}, by innermost line of the crate:")
        for k, v in by_line.most_common(30):
            print(f"{v / leaves:7.1f}/leaf  {k}")


if __name__ == "__main__":
    main()
