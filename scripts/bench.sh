#!/usr/bin/env bash
# Benchmarks of the MPD rig (figures, not tests): offline core, lock-step ROS rig throughput,
# highest free-running time_scale that still matches offline, loop latency, CPU per node.
#   bash scripts/bench.sh [--only offline,lockstep,free_scale,latency,cpu,recorder,montecarlo]
# Prints one table with the machine description and writes benchmarks/results/latest.json;
# logs of every rig run stay in benchmarks/results/runs/. Exit status 1 only when a benchmark
# broke (a node died, a run timed out), never for a missed target. Takes about 3-4 minutes.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/setup_env.sh" | grep -v "up to date" || true
# shellcheck source=env.sh
source "$ROOT/scripts/env.sh"

start=$SECONDS
rc=0
"$ROOT/.venv/bin/python" "$ROOT/benchmarks/run_all.py" "$@" || rc=$?
echo "[bench] total wall time $((SECONDS - start)) s (exit $rc)"
exit "$rc"
