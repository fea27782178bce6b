#!/usr/bin/env bash
# crane's cold Riccati solve against SLICOT's SB02MD, side by side (BENCHMARKS.md).
#
#   bash scripts/slicot/compare.sh [--calls N] [--rounds R] [--alternations K]
#
# Creates a virtual environment with slycot and numpy from PyPI (target/slicot-venv, once),
# builds the driver `examples/control_loop.rs` in the bench profile and the C harness
# `harness.c` (which calls slycot's Fortran `sb02md_` directly), then `compare.py`: the
# equations of the `control/riccati/cold` bench (every instant of tower test 1), both
# solutions checked against each other and by their residuals, both solvers timed the same
# way, alternately. Not part of `cargo test`.
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
VENV="$CARGO_TARGET_DIR/slicot-venv"
WORK="$CARGO_TARGET_DIR/slicot"
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import slycot, numpy' 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet slycot numpy
fi
LIB=$("$VENV/bin/python" -c 'import slycot._wrapper as w; print(w.__file__)')
# The Python library that extension module was linked against (its symbols must resolve).
PYLIB=$("$VENV/bin/python" -c 'import os, sysconfig as c; print(os.path.join(c.get_config_var("LIBDIR"), c.get_config_var("LDLIBRARY")))')
# One thread for SLICOT's LAPACK and BLAS (OpenBLAS), as crane uses one.
export OPENBLAS_NUM_THREADS=1
mkdir -p "$WORK"
gcc -O2 -o "$WORK/harness" scripts/slicot/harness.c -ldl
cargo build --profile bench --example control_loop
"$VENV/bin/python" scripts/slicot/compare.py \
  --driver "$CARGO_TARGET_DIR/release/examples/control_loop" \
  --harness "$WORK/harness" --lib "$LIB" --pylib "$PYLIB" --work "$WORK" \
  --json "$WORK/results.json" "$@"
