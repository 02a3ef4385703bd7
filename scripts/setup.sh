#!/usr/bin/env bash
# One command on a fresh Debian machine, as root: system packages, the package,
# then the main job on its small default.
set -euo pipefail
cd "$(dirname "$0")/.."
apt-get update
apt-get install -y $(grep -v '^#' scripts/debian-packages.txt)
bash scripts/bootstrap.sh
.venv/bin/python -m devcomp.experiment --treatment dc --envs 3
