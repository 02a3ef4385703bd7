#!/usr/bin/env bash
# The studies of docs/results/population.md (issue 8), one after another on this machine.
# Run it again after any stop: finished studies and runs are skipped, interrupted runs resume
# from their checkpoints. Stop it with `kill -TERM` of this script's process group.
#
#   nohup bash docs/results/studies/population.sh >> docs/results/studies/population.log 2>&1 &
#
# PYTHON: the interpreter with devcomp installed (default: python). STUDIES: where the study
# directories are (default: this script's folder). If you edit the package while this runs, run a
# frozen copy (a git worktree with its own .venv) with STUDIES pointing back here.
set -euo pipefail
PYTHON=${PYTHON:-python}
[[ $PYTHON == */* ]] && PYTHON=$(realpath -s "$PYTHON")  # a path, relative to where it was started
cd "${STUDIES:-$(dirname "$0")}"
run() {  # run NAME [study run flags...]
  local name=$1
  shift
  echo "== $(date -u +%FT%TZ) $name"
  mkdir -p "$name"
  "$PYTHON" -m devcomp.study run --out "$name" --checkpoint-every 2 --quiet "$@" >> "$name/study.log" 2>&1 \
    || { echo "$name stopped (status $?)"; exit 1; }
}
run pop200-g150 --preset pop200-g150                   # study 1: a tenth of the budget, 10 seeds
run pop20-g120 --preset pop20-g120 --adopt-from selection-e2   # the small corner, P = 20, G = 120
run paper-e2 --preset paper-e2                         # study 2: the whole published budget
run prose-g150 --preset prose-g150                     # study 3: the paper's prose simulator
run pop20-g1500 --preset pop20-g1500                   # study 4: published generations, P = 20
run base-mutation --preset base-mutation --adopt-from pop200-g150   # study 4: W0-only mutation
echo "== $(date -u +%FT%TZ) all done"
