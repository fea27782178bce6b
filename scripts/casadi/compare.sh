#!/usr/bin/env bash
# crane's generated dynamics against CasADi's generated C, side by side (BENCHMARKS.md).
#
#   bash scripts/casadi/compare.sh [--callgrind] [--quick] [--constant-params]
#
# Creates a virtual environment with casadi and numpy from PyPI (target/casadi-venv, once),
# builds crane in the bench profile (the `crane` binary for `crane eval`, the bench and the
# instruction-count driver `examples/dynamics_loop.rs`), runs the `dynamics/generated/*`
# criterion benches, then `compare.py`: CasADi's variants generated, compiled with
# `gcc -O3 -march=native`, checked against `crane eval` on the bench's 64 points and timed,
# next to crane's numbers. `--callgrind` adds instructions per call (valgrind); `--quick`
# shortens the bench. Not part of `cargo test`.
set -euo pipefail
cd "$(dirname "$0")/../.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
VENV="$CARGO_TARGET_DIR/casadi-venv"
callgrind=() quick=() extra=()
for a in "$@"; do
  case "$a" in
    --callgrind) callgrind=(--callgrind) ;;
    --quick) quick=(--warm-up-time 1 --measurement-time 3) ;;
    --constant-params) extra+=(--constant-params) ;;
    *) echo "unknown option $a" >&2; exit 2 ;;
  esac
done
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import casadi, numpy' 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet casadi numpy
fi
cargo build --profile bench --bin crane --example dynamics_loop
cargo bench --bench dynamics -- generated/ "${quick[@]}"
"$VENV/bin/python" scripts/casadi/compare.py \
  --crane "$CARGO_TARGET_DIR/release/crane" \
  --criterion "$CARGO_TARGET_DIR/criterion" \
  --work "$CARGO_TARGET_DIR/casadi" \
  --json "$CARGO_TARGET_DIR/casadi/results.json" \
  --driver "$CARGO_TARGET_DIR/release/examples/dynamics_loop" \
  "${callgrind[@]}" "${extra[@]}"
