#!/usr/bin/env bash
# The studies of docs/results/paper-table.md (issue 21), one after another on this machine, after
# what is left of population.sh's queue. Run it again after any stop: finished studies and runs
# are skipped, interrupted runs resume from their checkpoints, and runs another study already has
# are adopted, not simulated again. Stop it with `kill -TERM` of its process group.
#
#   PYTHON=.venv/bin/python nohup bash docs/results/studies/paper-table.sh \
#       >> docs/results/studies/paper-table.log 2>&1 &
#
# PYTHON and STUDIES as in population.sh (run a frozen worktree while the package is edited).
set -euo pipefail

source "$(dirname "$0")/queue.sh"  # run, grown, enter_studies

main() {  # a function, so bash has read all of it before it starts (the file may change meanwhile)
  enter_studies "$0"
  run base-mutation --preset base-mutation --adopt-from pop200-g150      # 1: W0-only mutation
  run table-e2 --preset table-e2 --adopt-from pop200-g150                # 2: reverse DC at E = 2
  # 3: E = 3 and 4, DC, control and random, seeds 0-4 of both E; then 4: reverse DC at seeds 0-4,
  # so that every cell of the table has the same 5 seeds before any has 10 (at ~42 ms a simulation
  # the issue's 25 hours reach no further); then seeds 5-9 of all four, seed by seed (run_order).
  # A phase whose grid the study has grown past is skipped: run again, it would drop cells.
  grown table-e34 5 dc control random || run table-e34 --preset table-e34 --treatments dc control random --seeds 5
  grown table-e34 5 dc control random reverse-dc || run table-e34 --preset table-e34 --seeds 5
  run table-e34 --preset table-e34
  # The MuJoCo bodies under the paper's motor model (issue 35, docs/results/tasks.md), before the
  # whole budget: HalfCheetah at the quadruped table's E = 2 setting (P = 200, G = 150, seeds 0-9),
  # then Ant at E = 4, seeds 0-4, at the P and G that fit about 10 core-hours (P = 40, G = 90:
  # 3 x 5 x 40 x 90 x 4 = 216,000 simulations at the 165 ms a simulation measured on 2026-12-25).
  run cheetah-servo-e2 --task cheetah-dir --treatments dc control random --envs 2 --seeds 10 --population 200 --generations 150
  run ant-servo-e4 --task ant-dir --treatments dc control random --envs 4 --seeds 5 --population 40 --generations 90
  # 5: the whole budget at E = 2, seeds 2, 3, ... of the sequential plan in paper-e2/plan.json
  # (docs/results/paper-table.md); only with what is left of the issue's hours.
  run paper-e2 --preset paper-e2 --seeds 8
  echo "== $(date -u +%FT%TZ) all done"
}

main "$@"
