#!/usr/bin/env python3
"""Choose auto's rule (the multiple of the fold noise, the relative margin) and the screen's
radiance share by leave-one-object-out, from ER's CSVs.

    refshare experiment ER --data DIR ... --k 3,5,10 --seed 1 --no-anchors --out OUT
    python3 scripts/auto_loo.py OUT/ER [OUT2/ER ...]

ER's auto.csv holds, per (object, k) and candidate, the fold score, the fold noise (one standard
error of the paired per-image difference to the reference, the first candidate the screen left
open) and the screen's verdict; table.csv holds each candidate's error on the test photographs
(fitted alone, as `refshare fit --model KIND` fits it). The rule (crates/refshare/src/auto.rs) is
replayed on every (object, k) for each multiple `m`, margin and radiance share on a grid (a candidate is
open when its share of evaluations over the radiance bound is at most the share): keeping the
reference gives the lower-scoring of it and its variant (auto.csv's `stands_in_for`), and the
lowest-scoring open candidate replaces that only when it beats it by more than `m` x its noise
and by more than the margin x its score. `--plain-reference` replays the rule before stop 42,
which weighed the plain reference alone and let the variant stand in afterwards. Both pair the
noise with the plain reference, as auto.csv records it, so either rule is replayed exactly. A case's loss is the
log of the chosen candidate's test error over the best candidate's. Each object in turn is held
out; the setting with the lowest summed loss over the *other* objects (ties: the larger multiple,
the stricter share) is applied to it. Printed: per held-out object the multiple chosen without it and what it
picks; the multiple chosen on all objects; and, for the screen, every candidate it rejected with
that candidate's test error against the chosen one's. Several ER folders (runs with other
seeds, so other input photos) pool their cases, and an object is held out of all of them at once.
"""
import csv
import math
import sys
from collections import defaultdict
from pathlib import Path

MULTIPLES = [0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0]
# The screen's allowed share of evaluations over the radiance bound (1.01: no radiance test). The
# directional-albedo test and the non-finite test are kept as recorded.
SHARES = [0.02, 0.05, 0.10, 0.20, 0.30, 1.01]
# The relative margin: the share of the reference's fold score a candidate must also beat it by.
MARGINS = [0.0, 0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35]
# auto's candidate labels -> ER's method labels (the same settings fitted alone).
METHOD = {
    "diffuse-base, per-pixel albedo": "diffuse-base (per-pixel albedo)",
    "diffuse-base, one albedo": "diffuse-base (one albedo)",
    "lambertian (per pixel)": "lambertian (per point)",
    "hybrid: ward + one albedo": "hybrid (ward + one albedo)",
    "hybrid: lafortune + one albedo": "hybrid (lafortune + one albedo)",
    "diffuse-base, albedo prior": "diffuse-base (albedo prior)",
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
                    "over": float(row["screen_over_radiance"]),
                    "albedo_or_nan": row["screen_rejected"] not in ("", "not screened")
                    and "radiance bound" not in row["screen_rejected"]
                    and "brightest observation" not in row["screen_rejected"],
                    "rejected": row["screen_rejected"],
                    "test": test[key + (METHOD[row["candidate"]],)],
                    "chosen": row["chosen"] == "true",
                    "stands_in_for": row.get("stands_in_for", ""),
                }
            )
    return cases, test


def is_open(c, share):
    return math.isfinite(c["fold"]) and not c["albedo_or_nan"] and c["over"] <= share


PLAIN_REFERENCE = "--plain-reference" in sys.argv


def weighing(open_rows):
    """The reference, what keeping it gives (it, or its variant where that scores lower), the
    score a switch is weighed against, and the best plain candidate."""
    ref = open_rows[0]
    variants = [c for c in open_rows if c["stands_in_for"] == ref["label"] and c["fold"] < ref["fold"]]
    kept = min(variants, key=lambda c: c["fold"]) if variants else ref
    weighed = ref if PLAIN_REFERENCE else kept
    best = min((c for c in open_rows if not c["stands_in_for"]), key=lambda c: c["fold"])
    return ref, kept, weighed, best


def choose(cands, setting):
    multiple, margin, share = setting
    open_rows = [c for c in cands if is_open(c, share)]
    if not open_rows:
        return cands[0]
    ref, kept, weighed, best = weighing(open_rows)
    if best is not ref and math.isfinite(best["noise"]):
        if weighed["fold"] - best["fold"] > max(multiple * best["noise"], margin * weighed["fold"]):
            return best
    return kept


def loss(cases, keys, setting):
    total = 0.0
    for key in keys:
        oracle = min(c["test"] for c in cases[key])
        total += math.log(choose(cases[key], setting)["test"] / oracle)
    return total


def main():
    # Several ER folders (other seeds: other input photos) pool their cases; an object held out
    # is held out in every run.
    cases = {}
    folders = [a for a in sys.argv[1:] if not a.startswith("--")]
    for run, folder in enumerate(folders):
        for (obj, k), cands in load(Path(folder))[0].items():
            cases[(obj, k, run)] = cands
    objects = sorted({key[0] for key in cases})
    grid = [(m, r, sh) for m in MULTIPLES for r in MARGINS for sh in SHARES]
    # Ties: the larger multiple and margin, the stricter screen (the safer setting).
    pick = lambda keys: min(grid, key=lambda g: (round(loss(cases, keys, g), 9), -g[0], -g[1], g[2]))
    print("held out   (m, margin, share)   k: chosen candidate -> test (best candidate's test)")
    for held in objects:
        g = pick([k for k in cases if k[0] != held])
        picks = []
        for key in sorted(k for k in cases if k[0] == held):
            c = choose(cases[key], g)
            best = min(c2["test"] for c2 in cases[key])
            run = f" (run {key[2] + 1})" if len(folders) > 1 else ""
            picks.append(f"{key[1]}{run}: {c['label']} -> {c['test']:.4f} ({best:.4f})")
        print(f"{held:<10} {str(g):<18} " + "; ".join(picks))
    g = pick(list(cases))
    print(f"all objects: (m, margin, share) = {g}, summed log-loss {loss(cases, list(cases), g):.4f}")
    print("summed log-loss at share 0.10, m (rows) by margin (columns " + " ".join(map(str, MARGINS)) + "):")
    for m in MULTIPLES:
        print(f"  m = {m:<4} " + " ".join(f"{loss(cases, list(cases), (m, r, 0.10)):.3f}" for r in MARGINS))
    # The plateau's edges between the grid's margins, per run, at m = 3 (docs/RESULTS.md, "auto's rule").
    fine = [0.10, 0.15, 0.20, 0.25, 0.28, 0.29, 0.30, 0.31, 0.32, 0.33, 0.35]
    print("summed log-loss per run at m = 3, share 0.10, margin " + " ".join(map(str, fine)) + ":")
    for run, folder in enumerate(folders):
        keys = [k for k in cases if k[2] == run]
        print(f"  {folder:<16} " + " ".join(f"{loss(cases, keys, (3.0, r, 0.10)):.3f}" for r in fine))
    # The gap the margin falls into: every case whose lowest fold score is another candidate's, by
    # that candidate's gain as a share of the score it is weighed against, and what switching does
    # on the test photographs (docs/RESULTS.md, "auto's rule: the family's score").
    print("fold gains over what keeping the reference gives (share; test error switched / kept):")
    gains = []
    for key, cands in cases.items():
        ref, kept, weighed, best = weighing([c for c in cands if is_open(c, 0.10)])
        if best is not ref:
            gains.append(((weighed["fold"] - best["fold"]) / weighed["fold"], key, best, kept))
    for gain, key, best, kept in sorted(gains, key=lambda g: g[0]):
        print(f"  {gain:6.3f}  {key[0]} k={key[1]} run {key[2] + 1}: {best['label']} {best['test'] / kept['test']:.3f}")
    print("screen rejections (candidate's test error vs the chosen one's):")
    for key in sorted(cases):
        chosen = next((c for c in cases[key] if c["chosen"]), cases[key][0])
        for c in cases[key]:
            if not math.isnan(c["over"]) and (c["over"] > 0.10 or c["albedo_or_nan"]):
                print(f"  {key[0]} k={key[1]} run {key[2] + 1}: {c['label']} over {100 * c['over']:.1f} %, test {c['test']:.4f} vs chosen {chosen['test']:.4f}")


if __name__ == "__main__":
    main()
