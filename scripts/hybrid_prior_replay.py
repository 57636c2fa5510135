#!/usr/bin/env python3
"""Replay auto's rule with the hybrids over the prior's per-pixel albedo (docs/RESULTS.md, "The
albedo prior"): as members of the rule, or standing in for the prior's variant where they score
lower. Summed log test error over the grid's cells (higher is worse).

    python3 scripts/hybrid_prior_replay.py docs/data/hybrid-prior-grid.csv /tmp/er27/ER

The grid (hybrid_base_folds' lines) gives the per-pixel, prior and hybrid rows; ER's auto.csv and
table.csv the one-albedo and per-pixel Lambertian rows and which hybrids auto validated. The
rule is replayed with its relative margin (0.25, the margin of the time) alone: the new rows'
fold noise was not measured.
"""
import csv
import math
import sys
from collections import defaultdict

MARGIN = 0.25
NEW = ["ward+prior", "lafortune+prior"]


def main():
    grid = defaultdict(dict)
    for r in csv.DictReader(open(sys.argv[1])):
        grid[(r["capture"].split("-", 1)[1], int(r["k"]))][r["candidate"]] = (float(r["fold_rms"]), float(r["test_rms"]))
    folds = defaultdict(dict)
    for r in csv.DictReader(open(f"{sys.argv[2]}/auto.csv")):
        folds[(r["object"], int(r["k"]))][r["candidate"]] = float(r["held_out_relative_rms"])
    tests = {(r["object"], int(r["k"]), r["method"]): float(r["relative_rms"]) for r in csv.DictReader(open(f"{sys.argv[2]}/table.csv"))}

    def pick(key, role):
        g, f = grid[key], folds[key]
        rows = {"per-pixel": g["per-pixel"], "ward+one": g["ward+one"], "lafortune+one": g["lafortune+one"]}
        rows["one"] = (f["diffuse-base, one albedo"], tests[key + ("diffuse-base (one albedo)",)])
        rows["lambertian"] = (f["lambertian (per pixel)"], tests[key + ("lambertian (per point)",)])
        if math.isnan(f["hybrid: ward + one albedo"]):  # auto validates the hybrids only when one albedo leads
            del rows["ward+one"], rows["lafortune+one"]
        if role == "rule":
            rows.update({n: g[n] for n in NEW})
        ref = rows["per-pixel"]
        best = min(rows, key=lambda n: rows[n][0])
        if best != "per-pixel" and ref[0] - rows[best][0] > MARGIN * ref[0]:
            return best, rows[best][1]
        stand = [("prior", g["prior"])] + ([(n, g[n]) for n in NEW] if role == "stand-in" else [])
        lower = [s for s in stand if s[1][0] < ref[0]]
        if lower:
            name, (_, test) = min(lower, key=lambda s: s[1][0])
            return name, test
        return "per-pixel", ref[1]

    total = defaultdict(float)
    for key in sorted(grid):
        cells = []
        for role in ["auto", "rule", "stand-in"]:
            name, test = pick(key, role)
            total[role] += math.log(test)
            cells.append(f"{role}: {name} {test:.4f}")
        print(key, " | ".join(cells))
    print("summed log test error:", {k: round(v, 4) for k, v in total.items()})


if __name__ == "__main__":
    main()
