#!/usr/bin/env python3
"""issue 22's criteria on ER runs with other seeds (other input photos): per (object, k), auto's
test error over the best baseline's and over per-pixel Lambertian's, and what auto chose.

    refshare experiment ER --data DIR ... --k 3,5,10 --seed S --no-anchors --out OUT_S
    python3 scripts/er_seeds.py OUT_1/ER OUT_2/ER ...

The baselines are issue 22's, as ER's generated table takes them (real_bench::BASELINES):
per-pixel Lambertian, (homogeneous) Ward, Cook-Torrance, Lafortune and no sharing. The column
"strict" also counts Ward and Cook-Torrance fitted per point.
"""
import csv
import sys
from collections import defaultdict

BASELINES = ["lambertian (per point)", "ward", "cook-torrance", "lafortune (3 lobes)", "no sharing"]
STRICT = BASELINES + ["ward (per point)", "cook-torrance (per point)"]


def load(folder):
    test = defaultdict(dict)
    for row in csv.DictReader(open(f"{folder}/table.csv")):
        test[(row["object"], int(row["k"]))][row["method"]] = float(row["relative_rms"])
    chosen = {}
    for row in csv.DictReader(open(f"{folder}/auto.csv")):
        if row["chosen"] == "true":
            chosen[(row["object"], int(row["k"]))] = row["candidate"]
    return test, chosen


def main():
    runs = [load(f) for f in sys.argv[1:]]
    keys = sorted(set().union(*(t.keys() for t, _ in runs)))
    head = " | ".join(f"{f}: auto / best, / lambertian, strict, chosen" for f in sys.argv[1:])
    print(f"| object | k | {head} |")
    print("|---|---|" + "---|" * len(runs))
    misses = [0] * len(runs)
    for key in keys:
        cells = []
        for i, (test, chosen) in enumerate(runs):
            t = test.get(key)
            if not t:
                cells.append("")
                continue
            best = min(BASELINES, key=lambda m: t[m])
            r, rl = t["auto"] / t[best], t["auto"] / t["lambertian (per point)"]
            misses[i] += r > 0.97 or rl > 1.0
            flag = "**" if r > 0.97 or rl > 1.0 else ""
            strict = t["auto"] / min(t[m] for m in STRICT)
            cells.append(f"{flag}{r:.3f}{flag} ({best}), {rl:.3f}, {strict:.3f}, {chosen.get(key, '?')}")
        print(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + " |")
    for f, m in zip(sys.argv[1:], misses):
        print(f"{f}: {m} of {sum(1 for k in keys if k in runs[0][0])} cells miss 0.97x the best baseline or 1.0x Lambertian")


if __name__ == "__main__":
    main()
