#!/bin/bash
# The diffuse base's residual-scale ridge on the eight DiLiGenT objects, for
# scripts/scale_ridge_loo.py: per object, K and setting, the error on the test photographs of
# `refshare fit --model diffuse-base --k K --seed 1 --set SETTING` (ER's inputs), as CSV.
#
#     scripts/scale_ridge_grid.sh [REFSHARE] > grid.csv
set -euo pipefail
bin=${1:-target/release/refshare}
data=../shared/data
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "object,k,setting,relative_rms"
for k in 3 5 10; do
  for dir in diligent-ball diligent-cat diligent-reading diligent8-buddha diligent8-cow diligent8-goblet diligent8-pot1 diligent8-pot2; do
    for set in residual_scale=false scale_ridge=0.001 scale_ridge=0.003 scale_ridge=0.01 scale_ridge=0.03 scale_ridge=0.1; do
      "$bin" fit --capture "$data/$dir" --k "$k" --seed 1 --model diffuse-base --set "$set" --out "$out/m.rsm" --force >/dev/null 2>&1
      e=$("$bin" eval --model "$out/m.rsm" --capture "$data/$dir" 2>&1 | sed -n 's/^relative RMS error over .*: \([0-9.]*\) .*/\1/p')
      echo "${dir#*-},$k,$set,$e"
    done
  done
done
