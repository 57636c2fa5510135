#!/usr/bin/env python3
"""Choose the albedo prior of auto's variant of its first candidate (ALBEDO_PRIOR and
ALBEDO_PRIOR_RADIUS in crates/refshare/src/auto.rs) by leave-one-object-out over the eight
DiLiGenT objects (docs/RESULTS.md, "The albedo prior").

    cargo build --release -p refshare-lab --examples
    for k in 3 5 10; do for d in DIR...; do
        target/release/examples/prior_folds $d $k 1 2 4 1@0.03 1@0.1 1@0.3 >> grid.csv
    done; done
    python3 scripts/prior_loo.py grid.csv docs/RESULTS.md

(the grid of RESULTS is docs/data/albedo-prior-grid.csv, with a header line; a setting is
PRIOR@RADIUS, the window's half-width as a fraction of the grid's larger side, no radius: the
whole surface).

grid.csv (prior_folds' lines: object folder, k, setting, fold score, test error, test error with
saturated pixels) holds the per-pixel diffuse base's fold score and test error at each setting.
The other candidates' fold scores, the fold noise of the best of them and every candidate's test
error come from ER's section of RESULTS.md (the `auto` lines and the per-object tables of the same
seed-1 run, which had no variant). The rule is replayed per (object, k): the lowest-scoring
other candidate replaces the plain per-pixel one only when it beats it by more than max(3 x its
fold noise, 0.25 x the per-pixel score: the rule of the time); where the per-pixel candidate is kept, the variant
stands in for it when its fold score is lower. A case's loss is the log of the chosen
candidate's test error ("chosen" in the table); each object in turn is held out and the setting
with the lowest summed loss over the others is applied to it. A gate was tried too: the variant
validated only where the one-albedo candidate's fold score is at most a gate times the per-pixel
one's (ties: the larger gate, fewer conditions, then the order of the grid). auto takes the
second block's choice: a local window (the whole surface fools the folds, tests/real_kinds.rs)
and no gate (it gains nothing left out).
"""
import csv
import math
import re
import sys
from collections import defaultdict

from auto_loo import METHOD  # auto's candidate labels -> ER's method rows
NONE = "none"  # no variant: the rule without it
# The gate: the variant is validated only where the one-albedo candidate's fold score is at most
# this multiple of the per-pixel candidate's (inf: always).
GATES = [0.9, 1.0, 1.1, 1.25, 1.5, 2.0, math.inf]
AUTO_LINE = re.compile(r"^- `auto`, (\S+) k = (\d+) \(\d+-fold\): (.*?) → \*\*(.*?)\*\* \(rule: (.*)\)$")


def results_cases(path):
    """Per (object, k): the candidates' fold scores and test errors, and the best one's noise."""
    tests, cases, section = {}, {}, None
    for line in open(path, encoding="utf-8"):
        line = line.rstrip("\n")
        if line.startswith("### "):
            section = line[4:].strip()
        elif line.startswith("| ") and section and not line.startswith("| method") and not line.startswith("|---"):
            cells = [c.strip().strip("*") for c in line.strip("|").split("|")]
            values = (cells[1], cells[3], cells[5]) if len(cells) == 7 else ()
            if all(re.fullmatch(r"[0-9.]+", v) for v in values):
                for k, v in zip((3, 5, 10), values):
                    tests.setdefault((section, k, cells[0]), float(v))
        m = AUTO_LINE.match(line)
        if m:
            obj, k = m.group(1), int(m.group(2))
            folds = {}
            for part in m.group(3).split("; "):
                label, score = part.rsplit(" ", 1) if not part.endswith("not validated") else (part[: -len(" not validated")], "nan")
                if label in METHOD:  # the variant itself, if listed, comes from the grid
                    folds[label] = float(score)
            noise = re.search(r"3 x fold noise ([0-9.]+)", m.group(5))
            cases[(obj, k)] = {"folds": folds, "noise": float(noise.group(1)) if noise else float("nan")}
    for (obj, k), case in cases.items():
        case["tests"] = {label: tests[(obj, k, METHOD[label])] for label in case["folds"]}
    return cases


def grid_of(path):
    grid = defaultdict(dict)
    for row in csv.reader(open(path)):
        if row[0] == "capture":  # a header line
            continue
        obj = row[0].split("-", 1)[1]
        setting = row[2] if "@" in row[2] else f"{float(row[2]):g}"
        grid[(obj, int(row[1]))][setting] = (float(row[3]), float(row[4]))
    return grid


def choose(case, variant):
    """The test error of the candidate the rule picks, with `variant` = (fold, test) or None."""
    plain = "diffuse-base, per-pixel albedo"
    ref_fold, ref_test = case["folds"][plain], case["tests"][plain]
    others = [(f, case["tests"][lbl]) for lbl, f in case["folds"].items() if lbl != plain and math.isfinite(f)]
    if others:
        best_fold, best_test = min(others)
        noise = case["noise"] if math.isfinite(case["noise"]) else 0.0
        if ref_fold - best_fold > max(3 * noise, 0.25 * ref_fold):
            return best_test
    return variant[1] if variant and variant[0] < ref_fold else ref_test


def ratio(case):
    """The one-albedo candidate's fold score over the per-pixel one's (the gate's measure)."""
    return case["folds"]["diffuse-base, one albedo"] / case["folds"]["diffuse-base, per-pixel albedo"]


def main():
    grid, cases = grid_of(sys.argv[1]), results_cases(sys.argv[2])
    keys = sorted(k for k in grid if k in cases)
    settings = [p for p in grid[keys[0]] if all(p in grid[k] for k in keys)]
    options = [NONE] + [(p, g) for p in settings for g in GATES]
    variant = lambda key, o: None if o == NONE or ratio(cases[key]) > o[1] else grid[key][o[0]]
    pick_test = lambda key, o: choose(cases[key], variant(key, o))
    loss = lambda ks, o: sum(math.log(pick_test(k, o)) for k in ks)
    plain = "diffuse-base, per-pixel albedo"
    head = " | ".join(f"{p}: fold / test / chosen" for p in settings)
    print(f"| object | k | one albedo / per-pixel (folds) | no prior: fold / test / chosen | {head} |")
    print("|---|---|---|---|" + "---|" * len(settings))
    for key in keys:
        c = cases[key]
        cells = [f"{ratio(c):.2f}", f"{c['folds'][plain]:.4f} / {c['tests'][plain]:.4f} / {pick_test(key, NONE):.4f}"]
        cells += [f"{grid[key][p][0]:.4f} / {grid[key][p][1]:.4f} / {pick_test(key, (p, math.inf)):.4f}" for p in settings]
        print(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + " |")
    # Ties: no variant, then the larger gate (fewer conditions), then the grid's order.
    order = lambda o: (0, 0, 0) if o == NONE else (1, -o[1], settings.index(o[0]))
    best_of = lambda ks, opts: min(opts, key=lambda o: (round(loss(ks, o), 9), order(o)))
    local = [NONE] + [(p, math.inf) for p in settings if "@" in p]
    for label, opts in [("every setting and gate", options), ("local windows, no gate (auto's choice)", local)]:
        print(f"{label}: held out -> (setting, gate) chosen on the others; its cases' test error (no variant's)")
        total_loo, total_none = 0.0, 0.0
        for held in sorted({o for o, _ in keys}):
            train = [k for k in keys if k[0] != held]
            best = best_of(train, opts)
            mine = [k for k in keys if k[0] == held]
            total_loo += loss(mine, best)
            total_none += loss(mine, NONE)
            picks = "; ".join(f"k={k[1]}: {pick_test(k, best):.4f} ({pick_test(k, NONE):.4f})" for k in mine)
            print(f"  {held:<8} {best!s:<18} {picks}")
        print(f"  summed log-error, leave-one-object-out {total_loo:.4f} vs no variant {total_none:.4f}")
    print(f"on all objects: {best_of(keys, options)}, without a gate among local windows {best_of(keys, local)};")
    print(f"summed log-error by gate (rows) and setting (columns {settings}):")
    print(f"  no variant {loss(keys, NONE):.4f}")
    for g in GATES:
        print(f"  gate {g:<5} " + " ".join(f"{loss(keys, (p, g)):.4f}" for p in settings))


if __name__ == "__main__":
    main()
