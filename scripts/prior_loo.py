#!/usr/bin/env python3
"""Would `auto` gain from the per-pixel diffuse base with an albedo prior (`albedo_prior`) as a
variant of its first candidate? Replayed by leave-one-object-out over the eight DiLiGenT objects
(docs/RESULTS.md, "The albedo prior": it would, and it is still not a candidate, for a synthetic
capture fools its folds).

    cargo build --release -p refshare-lab --examples
    for k in 3 5 10; do for d in DIR...; do
        target/release/examples/prior_folds $d $k 1 2 4 >> grid.csv
    done; done
    python3 scripts/prior_loo.py grid.csv docs/RESULTS.md

(the grid of RESULTS is docs/data/albedo-prior-grid.csv, with a header line).

grid.csv (prior_folds' lines: object folder, k, prior, fold score, test error, test error with
saturated pixels) holds the per-pixel diffuse base's fold score and test error at each prior. The
other candidates' fold scores, the fold noise of the best of them and every candidate's test error
come from ER's section of RESULTS.md (the `auto` lines and the per-object tables of the same
seed-1 run). The rule is replayed per (object, k) for each prior: the variant with the prior
stands in for the plain per-pixel candidate when its fold score is lower; the lowest-scoring other
candidate replaces the reference only when it beats it by more than max(3 x its fold noise, 0.25 x
the reference's score). The fold noise is the one RESULTS gives, paired against the plain
per-pixel candidate: an approximation where the variant stands in (there the relative term is the
larger one in every case of the run this was written for). A case's loss is the log of the chosen
candidate's test error ("chosen" in the table); each object in turn is held out and the prior with the lowest summed loss
over the others is applied to it. The variant is validated only where the one-albedo candidate's
fold score is at most a gate times the per-pixel candidate's (few materials: the surface's albedo
is a good guess); prior and gate are chosen together (ties: the smaller gate, then the smaller
prior).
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
        grid[(obj, int(row[1]))][float(row[2])] = (float(row[3]), float(row[4]))
    return grid


def choose(case, variant):
    """The test error of the candidate the rule picks, with `variant` = (fold, test) or None."""
    plain = "diffuse-base, per-pixel albedo"
    ref_fold, ref_test = case["folds"][plain], case["tests"][plain]
    if variant and variant[0] < ref_fold:
        ref_fold, ref_test = variant
    others = [(f, case["tests"][lbl]) for lbl, f in case["folds"].items() if lbl != plain and math.isfinite(f)]
    if not others:
        return ref_test
    best_fold, best_test = min(others)
    noise = case["noise"] if math.isfinite(case["noise"]) else 0.0
    return best_test if ref_fold - best_fold > max(3 * noise, 0.25 * ref_fold) else ref_test


def ratio(case):
    """The one-albedo candidate's fold score over the per-pixel one's (the gate's measure)."""
    return case["folds"]["diffuse-base, one albedo"] / case["folds"]["diffuse-base, per-pixel albedo"]


def main():
    grid, cases = grid_of(sys.argv[1]), results_cases(sys.argv[2])
    keys = sorted(k for k in grid if k in cases)
    priors = sorted({p for k in keys for p in grid[k] if p > 0} & set.intersection(*(set(grid[k]) for k in keys)))
    options = [NONE] + [(p, g) for p in priors for g in GATES]
    variant = lambda key, o: None if o == NONE or ratio(cases[key]) > o[1] else grid[key][o[0]]
    pick_test = lambda key, o: choose(cases[key], variant(key, o))
    loss = lambda ks, o: sum(math.log(pick_test(k, o)) for k in ks)
    plain = "diffuse-base, per-pixel albedo"
    head = " | ".join(f"prior {p}: fold / test / chosen" for p in priors)
    print(f"| object | k | one albedo / per-pixel (folds) | no prior: fold / test / chosen | {head} |")
    print("|---|---|---|---|" + "---|" * len(priors))
    for key in keys:
        c = cases[key]
        cells = [f"{ratio(c):.2f}", f"{c['folds'][plain]:.4f} / {c['tests'][plain]:.4f} / {pick_test(key, NONE):.4f}"]
        cells += [f"{grid[key][p][0]:.4f} / {grid[key][p][1]:.4f} / {pick_test(key, (p, math.inf)):.4f}" for p in priors]
        print(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + " |")
    # Ties: the smaller gate (fewer validations), then the smaller prior.
    order = lambda o: (0, 0) if o == NONE else (o[1], o[0])
    print("held out: (prior, gate) chosen on the others -> its cases' test error (no variant's)")
    objects = sorted({o for o, _ in keys})
    total_loo, total_none = 0.0, 0.0
    for held in objects:
        train = [k for k in keys if k[0] != held]
        best = min(options, key=lambda o: (round(loss(train, o), 9), order(o)))
        mine = [k for k in keys if k[0] == held]
        total_loo += loss(mine, best)
        total_none += loss(mine, NONE)
        picks = "; ".join(f"k={k[1]}: {pick_test(k, best):.4f} ({pick_test(k, NONE):.4f})" for k in mine)
        print(f"  {held:<8} {best!s:<12} {picks}")
    print(f"summed log-error, leave-one-object-out {total_loo:.4f} vs no variant {total_none:.4f}")
    best = min(options, key=lambda o: (round(loss(keys, o), 9), order(o)))
    print(f"on all objects: {best}; summed log-error by gate (rows) and prior (columns {priors}):")
    print(f"  no variant {loss(keys, NONE):.4f}")
    for g in GATES:
        print(f"  gate {g:<5} " + " ".join(f"{loss(keys, (p, g)):.4f}" for p in priors))


if __name__ == "__main__":
    main()
