#!/usr/bin/env python3
"""Choose auto's rule and screen constants by leave-one-object-out, from auto_trial's CSV.

    cargo run --release -p refshare-lab --example auto_trial -- trial.csv 3,5,10 DIR...
    python3 scripts/auto_loo.py trial.csv

For each constant setting on a grid, the rule (docs: crates/refshare/src/auto.rs) is replayed on
every (object, k) from the recorded fold scores, fold noise and screen measurements; its loss is
the log of the chosen candidate's test error over the best candidate's. Each object in turn is
held out: the setting with the lowest summed loss over the *other* objects is applied to it. The
script prints, per held-out object, the setting chosen without it and what that setting picks
for it, then the setting chosen on all objects (the default).
"""
import csv
import itertools
import math
import sys
from collections import defaultdict

MULTIPLES = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0]
RADIANCE_SHARES = [0.02, 0.05, 0.10, 0.20, 0.30, 1.01]


def load(path):
    cases = defaultdict(list)
    with open(path) as f:
        for row in csv.DictReader(f):
            if not row["fold_rms"]:
                continue  # a baseline: not a candidate
            cases[(row["object"], int(row["k"]))].append(
                {
                    "label": row["method"],
                    "fold": float(row["fold_rms"]),
                    "noise": float(row["noise"]),
                    "over": float(row["over_radiance"]),
                    "test": float(row["test_rms"]),
                }
            )
    return cases


def choose(cands, multiple, share):
    """The rule on one case: reference = first open row, best replaces it beyond multiple x noise."""
    open_rows = [c for c in cands if math.isfinite(c["fold"]) and c["over"] <= share]
    if not open_rows:
        return cands[0]
    ref = open_rows[0]
    best = min(open_rows, key=lambda c: c["fold"])
    if best is ref:
        return ref
    # noise is the paired SE of best against the reference recorded by the trial
    return best if ref["fold"] - best["fold"] > multiple * best["noise"] else ref


def loss(cases, keys, setting):
    total = 0.0
    for key in keys:
        cands = cases[key]
        oracle = min(c["test"] for c in cands)
        total += math.log(choose(cands, *setting)["test"] / oracle)
    return total


def main():
    cases = load(sys.argv[1])
    objects = sorted({o for o, _ in cases})
    grid = list(itertools.product(MULTIPLES, RADIANCE_SHARES))
    print(f"{'held out':<18} {'chosen without it (multiple, share)':<38} k: chosen candidate -> test (best candidate)")
    for held in objects:
        train = [k for k in cases if k[0] != held]
        setting = min(grid, key=lambda s: (loss(cases, train, s), -s[0], -s[1]))
        picks = []
        for key in sorted(k for k in cases if k[0] == held):
            c = choose(cases[key], *setting)
            oracle = min(cases[key], key=lambda x: x["test"])
            picks.append(f"{key[1]}: {c['label']} -> {c['test']:.4f} ({oracle['test']:.4f})")
        print(f"{held:<18} {str(setting):<38} " + "; ".join(picks))
    setting = min(grid, key=lambda s: (loss(cases, list(cases), s), -s[0], -s[1]))
    print(f"all objects: {setting}, summed log-loss {loss(cases, list(cases), setting):.4f}")


if __name__ == "__main__":
    main()
