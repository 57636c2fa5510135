# Shared by the leave-one-object-out grids (scale_ridge_grid.sh, global_ridge_grid.sh): the
# binary (first argument, or the release build), the eight DiLiGenT folders, a scratch folder,
# and the test error of one fit to ER's inputs. Source it; `k` must be set before `test_error`.
bin=${1:-target/release/refshare}
data=../shared/data
objects="diligent-ball diligent-cat diligent-reading diligent8-buddha diligent8-cow diligent8-goblet diligent8-pot1 diligent8-pot2"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

# test_error DIR FIT-ARGS...: `refshare fit --k $k --seed 1 FIT-ARGS` on DIR, then the relative
# RMS error `refshare eval` prints over every other photograph.
test_error() {
  local dir=$1
  shift
  "$bin" fit --capture "$data/$dir" --k "$k" --seed 1 "$@" --out "$out/m.rsm" --force >/dev/null 2>&1
  "$bin" eval --model "$out/m.rsm" --capture "$data/$dir" 2>&1 | sed -n 's/^relative RMS error over .*: \([0-9.]*\) .*/\1/p'
}
