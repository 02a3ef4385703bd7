#!/usr/bin/env bash
# The whole test suite: the checks (ruff, clang-format, mypy; also run per commit by
# .pre-commit-config.yaml), then the C++ tests under ctest, a smoke run of the benchmark
# binary (so it cannot rot), then pytest. Builds whatever is out of date first.
#
# As root on Debian it first installs whatever is missing of scripts/debian-packages.txt (the
# build) and scripts/debian-packages-test.txt (the real components some tests use: Chromium,
# Slurm and munge, ffmpeg, git, EGL), and starts a single-node Slurm (scripts/slurm-local.sh)
# for the tests unless one is up, stopping it after: as root no test skips. This is CI's suite
# (.ci/run runs this script). Without root nothing is installed or started, and each test whose
# component is missing skips, saying why (README.md, "Tests without root").
set -euo pipefail
cd "$(dirname "$0")/.."

# the packages of a list (one a line, # comments) that dpkg does not have installed
missing() {
  local p
  for p in $(grep -v '^#' "$1"); do
    [ "$(dpkg-query -W -f='${Status}' "$p" 2> /dev/null)" = "install ok installed" ] || echo "$p"
  done
}
# a Slurm node that takes jobs now (sinfo waits for a slurmctld that is not there: bounded)
slurm_up() {
  local states
  states=$(timeout 20 sinfo -h -o %T 2> /dev/null || true)
  grep -qE '^(idle|mixed|allocated)' <<< "$states"
}

if [ "$(id -u)" = 0 ] && command -v apt-get > /dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  build=$(missing scripts/debian-packages.txt)
  real=$(missing scripts/debian-packages-test.txt)
  if [ -n "$build$real" ]; then
    apt-get update
    if [ -n "$build" ]; then apt-get install -y $build; fi
    # the test components without recommends: only what they need to run
    if [ -n "$real" ]; then apt-get install -y --no-install-recommends $real; fi
  fi
  if ! slurm_up; then
    if bash scripts/slurm-local.sh; then
      trap 'bash scripts/slurm-local.sh stop' EXIT
    else
      echo "warning: no single-node Slurm on this machine; the Slurm test will skip and say why" >&2
    fi
  fi
fi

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
