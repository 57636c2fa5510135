#!/usr/bin/env python3
"""auto per material: which margin, chosen by leave-one-object-out (docs/RESULTS.md, "Two
objects side by side").

    for k in 3 5 10; do for d in DIRS...; do target/release/examples/materials_folds $d $k; done; done > GRID.csv
    python3 scripts/materials_loo.py GRID.csv

Each line of GRID.csv is one (object, k): the whole object's `auto` choice and `auto` per
material, each with its fold score and its error on the test photos, the fold noise of their
paired per-image differences and the smaller material's share of the pixels. The rule replayed
takes the per-material model where its fold score beats the whole's by more than
max(3 x noise, r x the whole's score). Loss: summed log test error (lower is better). An object
held out takes every line it is part of with it (a composite `a+b` goes with a and with b).
"""
import math
import sys

MARGINS = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, math.inf]


def load(path):
    rows = []
    for line in open(path):
        parts = line.strip().split(",")
        if len(parts) < 8 or parts[2] == "failed":
            continue
        obj, k = parts[0], int(parts[1])
        wf, mf, noise, wt, mt, share = map(float, parts[2:8])
        rows.append(dict(obj=obj, k=k, wf=wf, mf=mf, noise=noise, wt=wt, mt=mt, share=share))
    return rows


def takes_materials(r, margin):
    return r["wf"] - r["mf"] > max(3 * r["noise"], margin * r["wf"])


def loss(rows, margin):
    return sum(math.log(r["mt"] if takes_materials(r, margin) else r["wt"]) for r in rows)


def label(m):
    return "never" if m == math.inf else f"{m:.2f}"


def main():
    rows = load(sys.argv[1])
    print("| object | k | whole: fold, test | per material: fold, test | noise | smaller share | taken at r = 0, 0.1, 0.15, 0.2, 0.3 |")
    print("|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["obj"], r["k"])):
        taken = ", ".join("yes" if takes_materials(r, m) else "no" for m in [0.0, 0.1, 0.15, 0.2, 0.3])
        print(f"| {r['obj']} | {r['k']} | {r['wf']:.4f}, {r['wt']:.4f} | {r['mf']:.4f}, {r['mt']:.4f} "
              f"({r['mt'] / r['wt']:.3f}x) | {r['noise']:.4f} | {r['share']:.3f} | {taken} |")
    print()
    print("summed log test error by margin: " + ", ".join(f"{label(m)} {loss(rows, m):.4f}" for m in MARGINS))
    objects = sorted({o for r in rows for o in r["obj"].split("+")})
    total, chosen = 0.0, []
    for held in objects:
        train = [r for r in rows if held not in r["obj"].split("+")]
        test = [r for r in rows if held in r["obj"].split("+")]
        best = min(MARGINS, key=lambda m: (loss(train, m), m))
        chosen.append(best)
        total += loss(test, best)
        print(f"held out {held}: margin {label(best)}, its lines' loss {loss(test, best):.4f} "
              f"(never: {loss(test, math.inf):.4f})")
    print(f"leave-one-object-out: margins {', '.join(label(m) for m in chosen)}; summed {total:.4f}")


if __name__ == "__main__":
    main()
