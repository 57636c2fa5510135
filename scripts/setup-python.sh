#!/usr/bin/env bash
# Creates (if absent) the repository's Python environment `.venv` with what the Python package,
# its tests, the Mitsuba plugin and the cluster example need. Idempotent: rerunning only
# installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    echo "== creating .venv with $($PYTHON --version)"
    "$PYTHON" -m venv .venv
fi
echo "== installing Python packages into .venv"
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet "maturin>=1.16,<2" numpy pytest mypy "mitsuba>=3.6" "dask[distributed]"

# Mitsuba's vectorized llvm variants load the LLVM shared library at run time.
if ! ldconfig -p 2>/dev/null | grep -q 'libLLVM.so.19\|libLLVM-19'; then
    if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
        echo "== installing libllvm19 (Mitsuba's llvm_ad_rgb variant)"
        apt-get install -y -qq libllvm19 >/dev/null || { apt-get update -qq && apt-get install -y -qq libllvm19 >/dev/null; }
    else
        echo "note: libllvm19 missing and apt-get unavailable: the llvm_ad_rgb tests will be skipped"
    fi
fi
echo "== .venv ready: $(.venv/bin/python --version)"
