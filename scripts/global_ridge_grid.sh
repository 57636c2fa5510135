#!/bin/bash
# The one-albedo residual's ridge on the eight DiLiGenT objects, for scripts/global_ridge_loo.py:
# per object, K, candidate and ridge, the error on the test photographs of `refshare fit --k K
# --seed 1` (ER's inputs) for the three candidates of `auto` built on the one-albedo preset
# (diffuse-base with one albedo, and the Ward and Lafortune hybrids over it), as CSV.
#
#     scripts/global_ridge_grid.sh [REFSHARE] > grid.csv
set -euo pipefail
source "$(dirname "$0")/grid_common.sh"
echo "object,k,candidate,ridge,relative_rms"
for k in 3 5 10; do
  for dir in $objects; do
    for ridge in ${RIDGES:-1e-12 1e-10 1e-8 1e-6 1e-5 1e-4 1e-3}; do
      base="{\"albedo\":\"global\",\"ridge\":$ridge}"
      for cand in one ward lafortune; do
        case $cand in
          one) args=(--model diffuse-base --set albedo=global --set ridge=$ridge) ;;
          ward) args=(--model hybrid --set "base=$base") ;;
          lafortune) args=(--model hybrid --set lobe=lafortune --set "base=$base") ;;
        esac
        echo "${dir#*-},$k,$cand,$ridge,$(test_error "$dir" "${args[@]}")"
      done
    done
  done
done
