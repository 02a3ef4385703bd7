#!/usr/bin/env bash
# The whole test suite: C++ tests under ctest, a smoke run of the benchmark
# binary (so it cannot rot), then pytest. Builds whatever is out of date first.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
cmake --preset dev > /dev/null
cmake --build --preset dev -j "$(nproc)"
ctest --preset dev
./build/dev/devcomp_bench 1 1
.venv/bin/python -m pytest "$@"
