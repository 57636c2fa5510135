#!/bin/bash
# The diffuse base's residual-scale ridge on the eight DiLiGenT objects, for
# scripts/scale_ridge_loo.py: per object, K and setting, the error on the test photographs of
# `refshare fit --model diffuse-base --k K --seed 1 --set SETTING` (ER's inputs), as CSV.
#
#     scripts/scale_ridge_grid.sh [REFSHARE] > grid.csv
set -euo pipefail
source "$(dirname "$0")/grid_common.sh"
echo "object,k,setting,relative_rms"
for k in 3 5 10; do
  for dir in $objects; do
    for set in residual_scale=false scale_ridge=0.001 scale_ridge=0.003 scale_ridge=0.01 scale_ridge=0.03 scale_ridge=0.1; do
      echo "${dir#*-},$k,$set,$(test_error "$dir" --model diffuse-base --set "$set")"
    done
  done
done
