#!/usr/bin/env bash
# Creates .venv (once) and builds devcomp into it, editable, with its test and
# cluster extras. Needs the Debian packages of scripts/debian-packages.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
  .venv/bin/python -m pip install --quiet --upgrade pip
fi
# Build requirements by hand so the editable build can reuse build/ between runs.
.venv/bin/python -m pip install --quiet "scikit-build-core>=0.10" "pybind11>=2.12"
.venv/bin/python -m pip install --quiet --no-build-isolation -e ".[test,cluster]"
