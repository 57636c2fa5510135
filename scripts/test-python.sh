#!/usr/bin/env bash
# Builds the Python package (python/, an abi3 wheel) into .venv and runs its pytest suite.
# Run scripts/setup-python.sh once first (CI runs both). The wheel shares the workspace's
# target/ (release profile); it compiles the binding crate and the library crates whose features
# differ from the test build's (the test build's dev-dependency features are not the wheel's).
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -x .venv/bin/python ]; then
    echo "error: .venv is missing: run scripts/setup-python.sh first" >&2
    exit 1
fi
echo "== building the refshare wheel (maturin, release)"
start=$(date +%s)
rm -rf target/wheels
.venv/bin/maturin build --release --quiet -m python/Cargo.toml -i .venv/bin/python --out target/wheels
.venv/bin/python -m pip install --quiet --force-reinstall --no-deps target/wheels/refshare-*.whl
echo "   wheel built and installed in $(( $(date +%s) - start )) s: $(ls target/wheels)"
# The tests compare with the command line's own outputs: the binary `cargo test --workspace
# --release` builds (with the test build's features; a plain `cargo build -p refshare-cli` would
# compile the CLI's crates again without them). After `make test`'s cargo test this is a no-op.
cargo test --workspace --release --no-run --quiet
echo "== pytest python/tests"
REFSHARE_BIN="$PWD/target/release/refshare" .venv/bin/python -m pytest -q python/tests "$@"
