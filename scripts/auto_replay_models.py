#!/usr/bin/env python3
"""Replay auto's rule (crates/refshare/src/auto.rs) on the table that `auto` model files record,
to see whether a change of the rule would change their choice without refitting them.

    python3 scripts/auto_replay_models.py [--margin R] [--multiple M] MODEL.rsm ...

Reads each model's table from `refshare info` (the binary in target/release, or $REFSHARE_BIN)
and prints, per model, SAME or DIFF with the recorded choice and the replayed one. The rule
replayed is the current one: keeping the reference (the first row) gives the lower-scoring of it
and its variant (the albedo-prior row), and the lowest-scoring other row replaces that only when
it beats it by more than M x its fold noise (paired with the plain reference, as recorded) and
by more than R x that score. Screen rejections are not replayed: use it on models whose rows
all passed the screen (`refshare info` shows each row's screen line).
"""
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = os.environ.get("REFSHARE_BIN", str(ROOT / "target" / "release" / "refshare"))
VARIANT = "diffuse-base, albedo prior"
ROW = re.compile(r"  (\S.*?)\s{2,}held-out rel\. RMS ([0-9.]+|inf)(?: ± ([0-9.]+))?(  <- chosen)?")


def table(path):
    out = subprocess.run([BIN, "info", str(path)], capture_output=True, text=True, check=True).stdout
    rows, chosen = [], None
    for line in out.splitlines():
        m = ROW.match(line)
        if m:
            rows.append((m.group(1), float(m.group(2)), float(m.group(3)) if m.group(3) else float("nan")))
            if m.group(4):
                chosen = m.group(1)
    return rows, chosen


def replay(rows, margin, multiple):
    ref = rows[0]
    variants = [r for r in rows if r[0] == VARIANT and r[1] < ref[1]]
    kept = variants[0] if variants else ref
    best = min((r for r in rows if r[0] != VARIANT), key=lambda r: r[1])
    if best is not ref and best[2] == best[2]:
        if kept[1] - best[1] > max(multiple * best[2], margin * kept[1]):
            return best[0]
    return kept[0]


def main():
    args, margin, multiple = sys.argv[1:], 0.20, 3.0
    for flag in ("--margin", "--multiple"):
        if flag in args:
            i = args.index(flag)
            value = float(args[i + 1])
            del args[i : i + 2]
            margin, multiple = (value, multiple) if flag == "--margin" else (margin, value)
    for path in args:
        rows, chosen = table(path)
        if not rows:
            print(f"NONE {path}: no auto table (not an auto fit?)")
            continue
        again = replay(rows, margin, multiple)
        print(f"{'SAME' if again == chosen else 'DIFF'} {path}: {chosen} -> {again}")


if __name__ == "__main__":
    main()
