#!/bin/bash
# The one-albedo residual's ridge on the eight DiLiGenT objects, for scripts/global_ridge_loo.py:
# per object, K, candidate and ridge, the error on the test photographs of `refshare fit --k K
# --seed 1` (ER's inputs) for the three candidates of `auto` built on the one-albedo preset
# (diffuse-base with one albedo, and the Ward and Lafortune hybrids over it), as CSV.
#
#     scripts/global_ridge_grid.sh [REFSHARE] > grid.csv
set -euo pipefail
bin=${1:-target/release/refshare}
data=../shared/data
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "object,k,candidate,ridge,relative_rms"
for k in 3 5 10; do
  for dir in diligent-ball diligent-cat diligent-reading diligent8-buddha diligent8-cow diligent8-goblet diligent8-pot1 diligent8-pot2; do
    for ridge in ${RIDGES:-1e-12 1e-10 1e-8 1e-6}; do
      base="{\"albedo\":\"global\",\"ridge\":$ridge}"
      for cand in one ward lafortune; do
        case $cand in
          one) args=(--model diffuse-base --set albedo=global --set ridge=$ridge) ;;
          ward) args=(--model hybrid --set "base=$base") ;;
          lafortune) args=(--model hybrid --set lobe=lafortune --set "base=$base") ;;
        esac
        "$bin" fit --capture "$data/$dir" --k "$k" --seed 1 "${args[@]}" --out "$out/m.rsm" --force >/dev/null 2>&1
        e=$("$bin" eval --model "$out/m.rsm" --capture "$data/$dir" 2>&1 | sed -n 's/^relative RMS error over .*: \([0-9.]*\) .*/\1/p')
        echo "${dir#*-},$k,$cand,$ridge,$e"
      done
    done
  done
done
