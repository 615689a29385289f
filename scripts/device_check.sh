#!/usr/bin/env bash
# The accelerator check (scripts/device_check.py): tests, benchmarks and the CPU comparison,
# one JSON. On a GPU machine:   bash scripts/device_check.sh        (writes $OUT/device_check.json)
# Anywhere else:                bash scripts/device_check.sh PATH.json [--small ...]
# Needs the project importable (the repository root is put on PYTHONPATH) with jax[cuda] and
# the dev extras installed; JAX_PLATFORMS is unset so JAX takes the accelerator.
set -euo pipefail
cd "$(dirname "$0")/.."
unset JAX_PLATFORMS
export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
export XLA_PYTHON_CLIENT_PREALLOCATE=false  # the tests' subprocess shares the device
PY="${PYTHON:-python}"
if [[ $# -gt 0 && "$1" != --* ]]; then
  out="$1"; shift
  exec "$PY" scripts/device_check.py --out "$out" "$@"
fi
exec "$PY" scripts/device_check.py "$@"
