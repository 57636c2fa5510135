#!/usr/bin/env python3
"""Choose the diffuse base's residual-scale ridge by leave-one-object-out.

    scripts/scale_ridge_grid.sh > grid.csv
    python3 scripts/scale_ridge_loo.py grid.csv

Per (object, K) a setting's loss is the log of its test error over the best setting's. Each
object in turn is held out; the setting with the lowest summed loss over the other objects is
applied to it (ties: the stronger ridge). Printed: the summed loss per setting over all objects,
per held-out object the setting chosen without it and its loss there, and the setting chosen on
all objects.
"""
import csv
import math
import sys
from collections import defaultdict

rows = list(csv.DictReader(open(sys.argv[1])))
err = {(r["object"], int(r["k"]), r["setting"]): float(r["relative_rms"]) for r in rows if r["relative_rms"]}
settings = sorted({s for (_, _, s) in err}, key=lambda s: (s != "residual_scale=false", s))
objects = sorted({o for (o, _, _) in err})
cases = sorted({(o, k) for (o, k, _) in err})
loss = defaultdict(float)
for o, k in cases:
    best = min(err[(o, k, s)] for s in settings)
    for s in settings:
        loss[(o, k, s)] = math.log(err[(o, k, s)] / best)


def total(s, objs):
    return sum(loss[(o, k, s)] for (o, k) in cases if o in objs)


def choose(objs):
    return min(settings, key=lambda s: (round(total(s, objs), 6), -float(s.split("=")[1]) if "ridge" in s else 0))


print("| setting | " + " | ".join(objects) + " | all |")
print("|---|" + "---|" * (len(objects) + 1))
for s in settings:
    print(f"| {s} | " + " | ".join(f"{total(s, [o]):.3f}" for o in objects) + f" | {total(s, objects):.3f} |")
print()
for o in objects:
    chosen = choose([x for x in objects if x != o])
    print(f"held out {o}: chosen {chosen}, its loss there {total(chosen, [o]):.3f}")
print(f"chosen on all objects: {choose(objects)}")
