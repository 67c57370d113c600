#!/usr/bin/env python3
"""Where a profile of lmp falls in the DM2 sources, line by line: perf samples or callgrind Ir.

`perf report --sort srcline` charges a sample in an inlined helper (dot3, cross3, ...) to the
helper's line; this script charges it to the line that calls the helper (the innermost frame of
addr2line -i that is not a small helper), which is what an optimiser wants to read; a larger
function inlined whole (e.g. a fast path) keeps its own lines. For callgrind, whose
valgrind (3.19) reads no line table of gcc 12's objects (every line is 0), it maps the
instruction addresses (--dump-instr=yes) the same way.

    perf record -e cpu-clock -F 2000 -o paper.data lmp -in deck.in     # plugin built with -g
    python bench/profile_lines.py perf paper.data --so /path/to/dm2plugin.so [--top 40]

    valgrind --tool=callgrind --dump-instr=yes --callgrind-out-file=cg.out lmp -in deck.in
    python bench/profile_lines.py callgrind cg.out --so /path/to/dm2plugin.so

Prints: the share of each shared object and symbol (for callgrind with the number of calls and
the instructions per call), then of each function of the plugin with inlined functions on their
own, of each source line (read from the paths in the debug information), and with --blocks of
each block of lines of the unoptimised sources named in BLOCKS below.
"""

import argparse
import bisect
import collections
import re
import subprocess
import sys
from pathlib import Path

# blocks of dm2_law.cpp / pair_dm2.cpp (file, first line, last line, name) of the unoptimised
# sources (commits 140346b..903e455) profiled in bench/README.md; with --blocks only, as other
# revisions have other line numbers
BLOCKS = [
    ("dm2_law.cpp", 106, 117, "compute_pair: zero the result, read the history"),
    ("dm2_law.cpp", 118, 132, "compute_pair: normal, contact point, relative velocity (Eq. 6)"),
    ("dm2_law.cpp", 133, 141, "compute_pair: work of last step's damping (wprev)"),
    ("dm2_law.cpp", 142, 172, "compute_pair: link state (Table I), early returns"),
    ("dm2_law.cpp", 173, 187, "compute_pair: tangential spring rotation/increment"),
    ("dm2_law.cpp", 188, 216, "compute_pair: shear yield of links"),
    ("dm2_law.cpp", 217, 239, "compute_pair: central force, tension cap, energy"),
    ("dm2_law.cpp", 240, 252, "compute_pair: Coulomb friction"),
    ("dm2_law.cpp", 253, 262, "compute_pair: damping force and its dissipation"),
    ("dm2_law.cpp", 263, 272, "compute_pair: assemble force and torques"),
    ("dm2_law.cpp", 273, 290, "compute_pair: energy, store the history"),
    ("dm2_law.cpp", 58, 70, "central_force / central_energy (out of line)"),
    ("dm2_law.cpp", 72, 77, "yield_force (out of line)"),
    ("pair_dm2.cpp", 125, 160, "PairDM2::compute: set-up, clear per-atom arrays"),
    ("pair_dm2.cpp", 161, 192, "PairDM2::compute: neighbour loop, del, rsq, skip test"),
    ("pair_dm2.cpp", 193, 205, "PairDM2::compute: gather PairState (r, radii, v, omega, T)"),
    ("pair_dm2.cpp", 206, 208, "PairDM2::compute: call compute_pair, touch flag"),
    ("pair_dm2.cpp", 209, 238, "PairDM2::compute: events, dissipation and link tallies"),
    ("pair_dm2.cpp", 239, 257, "PairDM2::compute: add forces, torques, ev_tally"),
    ("pair_dm2.cpp", 258, 276, "PairDM2::compute: reverse comm, pvector"),
]


def samples(data):
    """(dso, symbol, offset) of every sample (top frame)."""
    out = subprocess.run(["perf", "script", "-i", str(data), "-G", "-F", "ip,sym,symoff,dso"],
                         capture_output=True, text=True, check=True).stdout
    rx = re.compile(r"^\s*([0-9a-f]+)\s+(.*?)\+0x([0-9a-f]+)\s+\((.*)\)\s*$")
    rx_nosym = re.compile(r"^\s*([0-9a-f]+)\s+\[unknown\]\s+\((.*)\)\s*$")
    for line in out.splitlines():
        m = rx.match(line)
        if m:
            yield m.group(4), m.group(2), int(m.group(3), 16)
            continue
        m = rx_nosym.match(line)
        if m:
            yield m.group(2), "[unknown]", 0


def symbol_table(so):
    """Demangled symbol name -> address in the file (text symbols)."""
    out = subprocess.run(["nm", "-C", "--defined-only", str(so)], capture_output=True,
                         text=True, check=True).stdout
    table = {}
    for line in out.splitlines():
        parts = line.split(None, 2)
        if len(parts) == 3 and parts[1] in "tTwW":
            # perf names a function without its parameter list
            table.setdefault(parts[2].split("(")[0], int(parts[0], 16))
    return table


# small inlined helpers whose cost belongs to the line that calls them
HELPERS = re.compile(r"(^|::)(dot3|cross3|zero_history|index|sqrt|fabs|pow|min|max)\b|^std::|"
                     r"^__|^MathSpecial::|^LAMMPS_NS::MathExtra::")


def outer_lines(so, addrs):
    """address -> (function, path, line) of the innermost frame of addr2line -i that is not a
    small helper (HELPERS): the line of the function that does the work, inlined or not."""
    addrs = sorted(set(addrs))
    if not addrs:
        return {}
    text = "\n".join(f"{a:x}" for a in addrs) + "\n"
    # addr2line -a prints the address before each chain of (function, file:line), innermost first
    out = subprocess.run(["addr2line", "-a", "-i", "-f", "-C", "-e", str(so)], input=text,
                         capture_output=True, text=True, check=True).stdout.splitlines()
    res, cur, chain = {}, None, []

    def flush():
        if cur is not None and chain:
            res[cur] = next((c for c in chain if not HELPERS.search(c[0])), chain[-1])
    k = 0
    while k < len(out):
        ln = out[k]
        if ln.startswith("0x"):
            flush()
            cur, chain = int(ln, 16), []
            k += 1
            continue
        if k + 1 < len(out):
            m = re.match(r"^(.*):(\d+|\?)", out[k + 1])
            if m:
                chain.append((ln.strip(), m.group(1),
                              int(m.group(2)) if m.group(2) != "?" else 0))
        k += 2
    flush()
    return res


def callgrind_costs(path):
    """Self Ir per (object, function, address) of a callgrind file (positions: instr line)."""
    names = {"ob": {}, "fl": {}, "fn": {}}
    ob = fn = None
    costs = collections.Counter()
    fn_self = collections.Counter()
    calls_to = collections.Counter()
    prev_addr = 0
    skip_next = False
    pending_cfn = None

    def resolve(kind, rest):
        m = re.match(r"^\((\d+)\)\s*(.*)$", rest)
        if m:
            if m.group(2):
                names[kind][m.group(1)] = m.group(2)
            return names[kind].get(m.group(1), m.group(1))
        return rest

    def pos(tok, prev):
        if tok == "*":
            return prev
        if tok.startswith("+"):
            return prev + int(tok[1:], 0)
        if tok.startswith("-"):
            return prev - int(tok[1:], 0)
        return int(tok, 0)

    with open(path) as fh:
        for line in fh:
            line = line.rstrip("\n")
            if not line or line[0] == "#":
                continue
            c = line[0]
            if c.isdigit() or c in "+-*":
                parts = line.split()
                addr = pos(parts[0], prev_addr)
                prev_addr = addr
                if skip_next:      # the inclusive cost of a call: not self cost
                    skip_next = False
                    continue
                ir = int(parts[2]) if len(parts) > 2 else 0
                costs[(ob, fn, addr)] += ir
                fn_self[(ob, fn)] += ir
                continue
            key, _, rest = line.partition("=")
            if key == "ob":
                ob = resolve("ob", rest)
            elif key in ("fl", "fi", "fe"):
                resolve("fl", rest)
            elif key == "fn":
                fn = resolve("fn", rest)
            elif key in ("cob", "cfi", "cfl"):
                if key == "cob":
                    resolve("ob", rest)
                else:
                    resolve("fl", rest)
            elif key == "cfn":
                pending_cfn = resolve("fn", rest)
            elif key == "calls":
                calls_to[pending_cfn] += int(rest.split()[0])
                skip_next = True
    return costs, fn_self, calls_to


def report_callgrind(args):
    costs, fn_self, calls_to = callgrind_costs(args.data)
    total = sum(fn_self.values())
    print(f"{total:.4g} instructions (Ir)\n\nby function (self, share of all Ir; calls; "
          f"instructions per call):")
    for (ob, fn), c in fn_self.most_common(args.top):
        n = calls_to.get(fn, 0)
        per = f"{n:10d} {c / n:8.0f}" if n else f"{'':10s} {'':8s}"
        print(f"  {100.0 * c / total:6.2f}%  {c:14d} {per}  {Path(str(ob)).name:14s} {fn}")
    so = Path(args.so).resolve()
    addrs = collections.Counter()
    for (ob, fn, addr), c in costs.items():
        if ob and Path(ob).name == so.name:
            addrs[addr] += c
    lines = outer_lines(so, list(addrs))
    by_loc = collections.Counter()
    for a, c in addrs.items():
        by_loc[lines.get(a, ("?", "?", 0))] += c
    print_lines(by_loc, total, args.top, "share of all Ir", args.blocks)
    law = [(fn, n) for fn, n in calls_to.items() if fn and fn.startswith("DM2::compute_pair")]
    npairs = max((n for fn, n in law), default=0)
    for (ob, fn), c in fn_self.items():
        if fn and fn.startswith("LAMMPS_NS::PairDM2::compute(") and npairs:
            print(f"\nPairDM2::compute: {c / npairs:.0f} instructions per call of the pair law "
                  f"({npairs} calls), self")


def print_lines(by_loc, n, top, what, blocks_too=False):
    """by_loc: Counter of (function, path, line)."""
    by_line = collections.Counter()
    by_fn = collections.Counter()
    for (fn, path, line), c in by_loc.items():
        by_line[(path, line)] += c
        by_fn[fn.split("(")[0]] += c
    print(f"\nby function, inlined ones on their own (helpers charged to their caller; {what}):")
    for fn, c in by_fn.most_common(top):
        print(f"  {100.0 * c / n:6.2f}%  {fn}")
    print(f"\nby source line (helpers charged to their caller; {what}):")
    cache = {}
    for (path, line), c in by_line.most_common(top):
        if path not in cache:
            try:
                cache[path] = Path(path).read_text().splitlines()
            except OSError:
                cache[path] = []
        src = cache[path]
        text = src[line - 1].strip()[:70] if 0 < line <= len(src) else ""
        print(f"  {100.0 * c / n:6.2f}%  {Path(path).name}:{line:<4d} {text}")
    if not blocks_too:
        return
    blocks = collections.Counter()
    for (path, line), c in by_line.items():
        f = Path(path).name
        name = next((b[3] for b in BLOCKS if b[0] == f and b[1] <= line <= b[2]),
                    f"{f}: other lines")
        blocks[name] += c
    print(f"\nby block of the unoptimised sources ({what}):")
    for name, c in blocks.most_common():
        if 100.0 * c / n >= 0.01:
            print(f"  {100.0 * c / n:6.2f}%  {name}")


def report_perf(args):
    all_s = list(samples(args.data))
    n = len(all_s)
    if n == 0:
        sys.exit("no samples")
    by_sym = collections.Counter((Path(d).name, s) for d, s, _ in all_s)
    print(f"{n} samples\n\nby symbol (share of all samples):")
    for (d, s), c in by_sym.most_common(args.top):
        print(f"  {100.0 * c / n:6.2f}%  {d:18s} {s}")
    so = Path(args.so).resolve()
    table = symbol_table(so)
    addrs = [table[s] + off for d, s, off in all_s if Path(d).name == so.name and s in table]
    lines = outer_lines(so, addrs)
    by_loc = collections.Counter(lines.get(a, ("?", "?", 0)) for a in addrs)
    print_lines(by_loc, n, args.top, "share of all samples", args.blocks)
    plt = sum(c for (d, s), c in by_sym.items() if s.endswith("@plt"))
    print(f"\nPLT stubs (calls through the procedure linkage table): {100.0 * plt / n:.2f}%")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("kind", choices=["perf", "callgrind"])
    ap.add_argument("data", help="perf.data or callgrind.out")
    ap.add_argument("--so", required=True, help="the dm2plugin.so that was profiled (with -g)")
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--blocks", action="store_true",
                    help="also sum by the blocks of the unoptimised sources (BLOCKS)")
    args = ap.parse_args(argv)
    if args.kind == "perf":
        report_perf(args)
    else:
        report_callgrind(args)


if __name__ == "__main__":
    main()
