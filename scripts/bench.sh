#!/usr/bin/env bash
# The speed suite of the MPD rig, perf/ (figures, not tests): offline core, lock-step ROS rig
# throughput (with monitor and recorder, and without), highest free-running time_scale that
# still matches offline, loop latency, CPU per node, recorder, Monte Carlo.
#   bash scripts/bench.sh [--only offline,lockstep,free_scale,latency,cpu,recorder,startup,montecarlo]
#                         (optional, by name only: soak, designs, search, live)
#                         [--baseline DIR | --baseline-ref REF]
# Prints one table with the machine description and writes perf/results/latest.json
# (and the lock-step run's per-process profile, perf/results/lockstep_profile.txt);
# logs of every rig run stay in perf/results/runs/. Exit status 1 only when a script
# broke (a node died, a run timed out), never for a missed target. Takes about 7 minutes.
# A/B against other code: --baseline DIR (a built checkout with its own .venv, e.g. of the
# landed code) or --baseline-ref REF (git worktree add build/baseline-REF REF, reused when
# present, set up by its own scripts/setup_env.sh) runs the lock-step, free-running scale,
# latency and CPU scripts on both rigs, alternating run by run, and prints them side by
# side (NAME.baseline, ratio); about twice as long for those four (see perf/run_all.py).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/setup_env.sh" | grep -v "up to date" || true
# shellcheck source=env.sh
source "$ROOT/scripts/env.sh"

start=$SECONDS
rc=0
"$ROOT/.venv/bin/python" "$ROOT/perf/run_all.py" "$@" || rc=$?
echo "[bench] total wall time $((SECONDS - start)) s (exit $rc)"
exit "$rc"
