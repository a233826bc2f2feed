#!/usr/bin/env bash
# The Python package (crates/python, issue 27) in a fresh virtual
# environment: build the abi3 wheel with maturin, install it, run its pytest
# suite (which also executes examples/python/quickstart.ipynb) against the
# `vdbench` binary that `cargo test --workspace` built.
#
# Cheap on CI's two cores: the wheel is built into the workspace's target/
# (CARGO_TARGET_DIR) in the dev profile with the test profile's opt-level
# (CARGO_PROFILE_DEV_OPT_LEVEL=1), so it reuses what `cargo test` compiled
# (`maturin build --profile test` would build a test harness); a user's
# `pip install ./crates/python` builds in release.
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
VENV="$CARGO_TARGET_DIR/python-ci/venv"
WHEELS="$CARGO_TARGET_DIR/python-ci/wheels"
rm -rf "$VENV" "$WHEELS"
python3 -m venv "$VENV"
PY="$VENV/bin/python"
"$PY" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.5,<2" numpy pandas pytest matplotlib nbclient nbformat ipykernel
CARGO_PROFILE_DEV_OPT_LEVEL=1 "$VENV/bin/maturin" build --quiet --profile dev -m crates/python/Cargo.toml \
    --interpreter "$PY" --out "$WHEELS"
"$PY" -m pip install --quiet --disable-pip-version-check --no-deps "$WHEELS"/vdbench-*.whl
export VDBENCH_BIN="${VDBENCH_BIN:-$CARGO_TARGET_DIR/debug/vdbench}"
set +e
"$PY" -m pytest -q -p no:cacheprovider crates/python/tests
rc=$?
set -e
# Exit 5 is "no tests collected": a suite that vanished is a failure.
if [ "$rc" -eq 5 ]; then
    echo "pytest collected no tests in crates/python/tests" >&2
    exit 1
fi
exit "$rc"
