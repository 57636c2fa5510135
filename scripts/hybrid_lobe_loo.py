#!/usr/bin/env python3
"""Replay the `hybrid` kind's default lobe (Ward or Lafortune) by leave-one-object-out.

    refshare experiment ER ... --out DIR        # writes DIR/ER/table.csv
    python3 scripts/hybrid_lobe_loo.py DIR/ER/table.csv

ER scores both hybrids over the one-albedo base (the kind's default base) on every object and K.
Per (object, K) a lobe's loss is the log of its test error over the better of the two. Each
object in turn is held out; the lobe with the lowest loss summed over the other objects is
applied to it. Printed: the summed loss per lobe and object, per held-out object the lobe chosen
without it and its loss there, and the lobe chosen on all objects.
"""
import csv
import math
import sys
from collections import defaultdict

LOBES = {"ward": "hybrid (ward + one albedo)", "lafortune": "hybrid (lafortune + one albedo)"}

errors = defaultdict(dict)
for r in csv.DictReader(open(sys.argv[1])):
    for lobe, method in LOBES.items():
        if r["method"] == method and r["relative_rms"]:
            errors[(r["object"], r["k"])][lobe] = float(r["relative_rms"])
cases = {c: e for c, e in errors.items() if len(e) == len(LOBES)}
objects = sorted({o for (o, _) in cases})
loss = defaultdict(float)
for (obj, _), e in cases.items():
    best = min(e.values())
    for lobe, err in e.items():
        loss[(obj, lobe)] += math.log(err / best)


def chosen(without=None):
    return min(LOBES, key=lambda lobe: sum(loss[(o, lobe)] for o in objects if o != without))


print("lobe," + ",".join(objects) + ",all")
for lobe in LOBES:
    row = [loss[(o, lobe)] for o in objects]
    print(lobe + "," + ",".join(f"{v:.3f}" for v in row) + f",{sum(row):.3f}")
print("held out,chosen without it,its loss,best possible")
for o in objects:
    pick = chosen(o)
    print(f"{o},{pick},{loss[(o, pick)]:.3f},{min(loss[(o, lobe)] for lobe in LOBES):.3f}")
print(f"chosen on all objects: {chosen()}")
