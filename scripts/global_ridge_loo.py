#!/usr/bin/env python3
"""Choose the one-albedo residual's ridge by leave-one-object-out.

    scripts/global_ridge_grid.sh > grid.csv
    python3 scripts/global_ridge_loo.py grid.csv

`auto` takes the best of its one-albedo candidates (one albedo, the Ward and the Lafortune
hybrid) when it leaves the per-pixel base, so per (object, K) a ridge's loss is the log of the
best candidate's test error at that ridge over the best at any ridge. Each object in turn is held
out; the ridge with the lowest loss summed over the other objects is applied to it (ties: the
stronger ridge). Printed: the summed loss per ridge and object, per held-out object the ridge
chosen without it and its loss there, and the ridge chosen on all objects.
"""
import csv
import math
import sys
from collections import defaultdict

rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["relative_rms"]]
errors = defaultdict(lambda: defaultdict(list))
for r in rows:
    errors[(r["object"], int(r["k"]))][r["ridge"]].append(float(r["relative_rms"]))
ridges = sorted({r["ridge"] for r in rows}, key=float)
objects = sorted({o for (o, _) in errors})
cases = [c for c in sorted(errors) if all(x in errors[c] for x in ridges)]
loss = {}
for case in cases:
    best = min(min(v) for v in errors[case].values())
    for x in ridges:
        loss[case + (x,)] = math.log(min(errors[case][x]) / best)


def total(x, objs):
    return sum(loss[case + (x,)] for case in cases if case[0] in objs)


def choose(objs):
    return min(ridges, key=lambda x: (round(total(x, objs), 6), -float(x)))


print("| ridge | " + " | ".join(objects) + " | all |")
print("|---|" + "---|" * (len(objects) + 1))
for x in ridges:
    print(f"| {x} | " + " | ".join(f"{total(x, [o]):.3f}" for o in objects) + f" | {total(x, objects):.3f} |")
print()
print("| held out | ridge chosen on the other seven | its loss there | the best ridge's loss there |")
print("|---|---|---|---|")
for o in objects:
    x = choose([p for p in objects if p != o])
    print(f"| {o} | {x} | {total(x, [o]):.3f} | {min(total(y, [o]) for y in ridges):.3f} |")
print()
print("chosen on all objects:", choose(objects))
