#!/usr/bin/env python3
"""Replay auto's rule on the tables that `auto` model files record, to see whether a change of
the rule would change their choice without refitting them.

    python3 scripts/auto_replay_models.py [--margin R] [--multiple M] MODEL.rsm ...

Reads each model's `provenance.auto` from `refshare info --json` (the binary in target/release,
or $REFSHARE_BIN) and replays scripts/auto_loo.py's rule on it (the current one; with
`--plain-reference`, the rule before stop 42), rows the screen rejected left out. Prints, per
model, SAME or DIFF with the recorded choice and the replayed one.
"""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import auto_loo  # noqa: E402  (the rule's replay, shared)

ROOT = Path(__file__).resolve().parent.parent
BIN = os.environ.get("REFSHARE_BIN", str(ROOT / "target" / "release" / "refshare"))


def rows(path):
    """auto_loo's rows for one model file, and the label it chose (None: not an auto fit)."""
    info = json.loads(subprocess.run([BIN, "info", "--json", str(path)], capture_output=True, text=True, check=True).stdout)
    auto = (info.get("provenance") or {}).get("auto")
    if not auto:
        return [], None
    recorded = auto["rows"]
    number = lambda x: math.nan if x is None else float(x)
    out = [
        {
            "label": r["label"],
            "fold": number(r["held_out_rms"]),
            "noise": number(r["noise"]),
            "over": 0.0,
            # Rejected by the screen: never open (auto_loo's flag for a rejection it keeps).
            "albedo_or_nan": bool((r.get("screen") or {}).get("rejected")),
            "stands_in_for": "" if r.get("stands_in_for") is None else recorded[r["stands_in_for"]]["label"],
        }
        for r in recorded
    ]
    return out, recorded[auto["chosen"]]["label"]


def main():
    args, margin, multiple = [a for a in sys.argv[1:] if a != "--plain-reference"], 0.20, 3.0
    for flag in ("--margin", "--multiple"):
        if flag in args:
            i = args.index(flag)
            value = float(args[i + 1])
            del args[i : i + 2]
            margin, multiple = (value, multiple) if flag == "--margin" else (margin, value)
    for path in args:
        cands, chosen = rows(path)
        if not cands:
            print(f"NONE {path}: no auto table (not an auto fit?)")
            continue
        again = auto_loo.choose(cands, (multiple, margin, 1.01))["label"]
        print(f"{'SAME' if again == chosen else 'DIFF'} {path}: {chosen} -> {again}")


if __name__ == "__main__":
    main()
