#!/usr/bin/env bash
# Creates .venv (once) and builds devcomp into it, editable, with its test and cluster extras
# and any others named: `bash scripts/bootstrap.sh --extras tasks,track`. Needs the Debian
# packages of scripts/debian-packages.txt.
#
# An extra goes in through this script (or `pip install -e '.[NAME]'`): `pip install '.[NAME]'`
# in this venv would replace the editable install by a normal one.
set -euo pipefail
cd "$(dirname "$0")/.."
extras=test,cluster
while [ $# -gt 0 ]; do
  case "$1" in
    --extras) [ $# -ge 2 ] || { echo "error: --extras needs a list, e.g. --extras tasks" >&2; exit 2; }
      extras="$extras,$2"; shift 2 ;;
    --extras=*) extras="$extras,${1#--extras=}"; shift ;;
    *) echo "usage: $0 [--extras NAME[,NAME...]]" >&2; exit 2 ;;
  esac
done
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
  .venv/bin/python -m pip install --quiet --upgrade pip
fi
# an extra pyproject.toml does not declare is an error here, not pip's warning
.venv/bin/python - "$extras" << 'PY'
import sys
try:
    import tomllib
except ImportError:  # Python 3.10: pip's own warning then
    sys.exit()
declared = tomllib.load(open("pyproject.toml", "rb"))["project"]["optional-dependencies"]
unknown = [e for e in sys.argv[1].split(",") if e and e not in declared]
if unknown:
    sys.exit(f"error: no extra {', '.join(unknown)} in pyproject.toml; the extras are {', '.join(declared)}")
PY
# Build requirements by hand so the editable build can reuse build/ between runs.
.venv/bin/python -m pip install --quiet "scikit-build-core>=0.10" "pybind11>=2.12"
.venv/bin/python -m pip install --quiet --no-build-isolation -e ".[$extras]"
