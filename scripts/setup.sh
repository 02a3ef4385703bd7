#!/usr/bin/env bash
# One command on a fresh Debian machine, as root: system packages, the package,
# then the main job on its small default.
#
#   bash scripts/setup.sh [--extras NAME[,NAME...]]   # e.g. --extras tasks: the MuJoCo tasks too
#
# The extras go into the editable install of .venv (scripts/bootstrap.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  "" | --extras | --extras=*) ;;
  *) echo "usage: $0 [--extras NAME[,NAME...]]" >&2; exit 2 ;;
esac
apt-get update
apt-get install -y $(grep -v '^#' scripts/debian-packages.txt)
bash scripts/bootstrap.sh "$@"
# A second run of this script reuses (or, if it was interrupted, resumes) the first one's run.
run=runs/dc-E3-seed0
if [ -e "$run/config.json" ]; then
  .venv/bin/python -m devcomp.experiment --resume "$run"
else
  .venv/bin/python -m devcomp.experiment --treatment dc --envs 3 --out "$run"
fi
