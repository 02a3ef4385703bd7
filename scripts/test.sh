#!/usr/bin/env bash
# The whole test suite: the checks (ruff, clang-format, mypy; also run per commit by
# .pre-commit-config.yaml), then the C++ tests under ctest, a smoke run of the benchmark
# binary (so it cannot rot), then pytest. Builds whatever is out of date first.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh

# The checks, first: a few seconds, and they fail before a five-minute run would.
if ! command -v clang-format > /dev/null; then
  echo "error: clang-format not found: install the Debian packages of scripts/debian-packages.txt" >&2
  exit 1
fi
.venv/bin/ruff check --quiet .
.venv/bin/ruff format --check --quiet .
find cpp tests/cpp bench python/src \( -name '*.cpp' -o -name '*.hpp' \) -print0 | sort -z \
  | xargs -0 clang-format --dry-run --Werror
.venv/bin/mypy

cmake --preset dev > /dev/null
cmake --build --preset dev -j "$(nproc)"
ctest --preset dev
./build/dev/devcomp_bench 1 1
.venv/bin/python -m pytest "$@"
