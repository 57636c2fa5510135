#!/usr/bin/env python3
"""Choose the multiple of the fold noise in auto's rule by leave-one-object-out, from ER's CSVs.

    refshare experiment ER --data DIR ... --k 3,5,10 --seed 1 --no-anchors --out OUT
    python3 scripts/auto_loo.py OUT/ER

ER's auto.csv holds, per (object, k) and candidate, the fold score, the fold noise (one standard
error of the paired per-image difference to the reference, the first candidate the screen left
open) and the screen's verdict; table.csv holds each candidate's error on the test photographs
(fitted alone, as `refshare fit --model KIND` fits it). The rule (crates/refshare/src/auto.rs) is
replayed on every (object, k) for each multiple `m` on a grid: the lowest-scoring open candidate
replaces the reference only when it beats it by more than `m` x its noise. A case's loss is the
log of the chosen candidate's test error over the best candidate's. Each object in turn is held
out; the multiple with the lowest summed loss over the *other* objects (ties: the larger, safer
one) is applied to it. Printed: per held-out object the multiple chosen without it and what it
picks; the multiple chosen on all objects; and, for the screen, every candidate it rejected with
that candidate's test error against the chosen one's.
"""
import csv
import math
import sys
from collections import defaultdict
from pathlib import Path

MULTIPLES = [0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0]
# auto's candidate labels -> ER's method labels (the same settings fitted alone).
METHOD = {
    "diffuse-base, per-pixel albedo": "diffuse-base (per-pixel albedo)",
    "diffuse-base, one albedo": "diffuse-base (one albedo)",
    "lambertian (per pixel)": "lambertian (per point)",
    "hybrid: ward + one albedo": "hybrid (ward + one albedo)",
}


def load(folder):
    test = {}
    with open(folder / "table.csv") as f:
        for row in csv.DictReader(f):
            test[(row["object"], int(row["k"]), row["method"])] = float(row["relative_rms"])
    cases = defaultdict(list)
    with open(folder / "auto.csv") as f:
        for row in csv.DictReader(f):
            key = (row["object"], int(row["k"]))
            cases[key].append(
                {
                    "label": row["candidate"],
                    "fold": float(row["held_out_relative_rms"]),
                    "noise": float(row["fold_noise"]),
                    "open": row["screen_rejected"] == "",
                    "rejected": row["screen_rejected"],
                    "test": test[key + (METHOD[row["candidate"]],)],
                    "chosen": row["chosen"] == "true",
                }
            )
    return cases, test


def choose(cands, multiple):
    open_rows = [c for c in cands if math.isfinite(c["fold"]) and c["open"]]
    if not open_rows:
        return cands[0]
    ref = open_rows[0]
    best = min(open_rows, key=lambda c: c["fold"])
    if best is ref or not math.isfinite(best["noise"]):
        return ref
    return best if ref["fold"] - best["fold"] > multiple * best["noise"] else ref


def loss(cases, keys, multiple):
    total = 0.0
    for key in keys:
        oracle = min(c["test"] for c in cases[key])
        total += math.log(choose(cases[key], multiple)["test"] / oracle)
    return total


def main():
    cases, test = load(Path(sys.argv[1]))
    objects = sorted({o for o, _ in cases})
    pick = lambda keys: min(MULTIPLES, key=lambda m: (loss(cases, keys, m), -m))
    print("held out      m   k: chosen candidate -> test (best candidate's test)")
    for held in objects:
        m = pick([k for k in cases if k[0] != held])
        picks = []
        for key in sorted(k for k in cases if k[0] == held):
            c = choose(cases[key], m)
            best = min(c2["test"] for c2 in cases[key])
            picks.append(f"{key[1]}: {c['label']} -> {c['test']:.4f} ({best:.4f})")
        print(f"{held:<12} {m:<4} " + "; ".join(picks))
    m = pick(list(cases))
    print(f"all objects: m = {m}, summed log-loss {loss(cases, list(cases), m):.4f}")
    for mm in MULTIPLES:
        print(f"  m = {mm:<4} summed log-loss {loss(cases, list(cases), mm):.4f}")
    print("screen rejections (candidate's test error vs the chosen one's):")
    for key in sorted(cases):
        chosen = next((c for c in cases[key] if c["chosen"]), cases[key][0])
        for c in cases[key]:
            if c["rejected"] and c["rejected"] != "not screened":
                print(f"  {key[0]} k={key[1]}: {c['label']} test {c['test']:.4f} vs chosen {chosen['test']:.4f}: {c['rejected']}")


if __name__ == "__main__":
    main()
