#!/usr/bin/env bash
# Run the virtual MPD rig: plant, estimator and controller as three ROS 2 processes, plus one
# observer that shows progress and writes the run's time series: the recorder (which also
# records the bag), or with --no-record the monitor. Bootstraps .venv on first use.
#
# Usage: scripts/run_rig.sh [options]
#   --scenario NAME|FILE   scenario to run (default: `mpd-scenario default`; `mpd-scenario list`)
#   --design NAME          named design of our controller (default: the scenario's, else
#                          default); `--design list` describes them
#   --mode lockstep|free   time mode (default lockstep: deterministic, as fast as possible)
#   --scale N              free-running speed, sim seconds per wall second (default 1)
#   --duration S           sim seconds to run (default: the scenario's duration)
#   --domain ID            ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID, else a random one in 1..100)
#   --namespace NS         run the rig under /NS with its own /NS/clock (two rigs, one domain)
#   --out DIR              run folder (default runs/<date>_<scenario>)
#   --plant-params FILE    parameter files (default config/<node>.yaml)
#   --estimator-params FILE
#   --controller-params FILE
#   --well FILE            the well description every node reads (default config/well.yaml)
#   --controller CMD       start the command line CMD as the controller, in place of ours
#                          (README, "Bring your own controller"); --controller-params FILE
#                          then gives it a parameter file of its own (default: none)
#   --no-record            do not record the run (default: a bag in the run folder)
#   --max-bag-duration S   split the bag into files of S sim seconds (default: one file)
#   --max-bag-size BYTES   split the bag into files of about BYTES (default: one file)
#   --live [[HOST:]PORT]   serve the run to Foxglove as it goes: a Foxglove WebSocket server
#                          in the rig's observer on HOST:PORT (default 127.0.0.1:8765; PORT 0:
#                          a free one, in the observer's log); open ws://HOST:PORT in Foxglove
#                          with the layout config/foxglove_layout.json
#   --end-wait S           how long a process that ended by itself with exit 0 waits for the
#                          plant to end the run before it counts as dead (default 30)
#   --quiet                no progress lines
# Ctrl-C stops every process cleanly. Exit status: 0 when the run completed, 1 when a node
# died (the message names it; its log is in the run folder), 2 on bad arguments. A process
# that ends by itself with exit 0 as the run ends (the observer, a controller of your own that
# stops on the end-of-run status) has not died; one that ends before the run's end has.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SCENARIO=""
DESIGN=""
MODE=lockstep
SCALE=1.0
DURATION=""
DOMAIN="${ROS_DOMAIN_ID:-}"
OUT=""
NAMESPACE=""
QUIET=""
RECORD=1
SPLIT=()
WELL="$ROOT/config/well.yaml"
CONTROLLER=""
CONTROLLER_PARAMS=""
LIVE=""
END_WAIT=30
declare -A PARAMS=([plant]="$ROOT/config/plant.yaml" [estimator]="$ROOT/config/estimator.yaml"
                   [controller]="$ROOT/config/controller.yaml")

usage() { awk 'NR > 1 && /^#/ {sub(/^# ?/, ""); print; next} NR > 1 {exit}' "$0"; }
die() { echo "run_rig: error: $*" >&2; exit 2; }
while [[ $# -gt 0 ]]; do
    case "$1" in
        --scenario) SCENARIO="${2:?}"; shift 2 ;;
        --design) DESIGN="${2:?}"; shift 2 ;;
        --mode) MODE="${2:?}"; shift 2 ;;
        --scale) SCALE="${2:?}"; shift 2 ;;
        --duration) DURATION="${2:?}"; shift 2 ;;
        --domain) DOMAIN="${2:?}"; shift 2 ;;
        --out) OUT="${2:?}"; shift 2 ;;
        --namespace) NAMESPACE="${2:?}"; shift 2 ;;
        --plant-params) PARAMS[plant]="${2:?}"; shift 2 ;;
        --estimator-params) PARAMS[estimator]="${2:?}"; shift 2 ;;
        --controller-params) PARAMS[controller]="${2:?}"; CONTROLLER_PARAMS="$2"; shift 2 ;;
        --controller) CONTROLLER="${2:?}"; shift 2 ;;
        --well) WELL="${2:?}"; shift 2 ;;
        --quiet) QUIET=--quiet; shift ;;
        --end-wait) END_WAIT="${2:?}"; shift 2 ;;
        --live) if [[ $# -gt 1 && "$2" != -* ]]; then LIVE="$2"; shift 2; else LIVE=8765; shift; fi ;;
        --no-record) RECORD=0; shift ;;
        --max-bag-duration|--max-bag-size) SPLIT+=("$1" "${2:?}"); shift 2 ;;
        -h|--help) usage; exit 0 ;;
        *) usage >&2; die "unknown option $1" ;;
    esac
done
[[ "$MODE" == lockstep || "$MODE" == free ]] || die "--mode must be lockstep or free"
for node in plant estimator controller; do
    [[ -f "${PARAMS[$node]}" ]] || die "parameter file ${PARAMS[$node]} not found"
done
[[ -f "$WELL" ]] || die "well file $WELL not found"
[[ "$END_WAIT" =~ ^[0-9]+$ && "$END_WAIT" -ge 1 ]] || die "--end-wait must be a whole number of seconds >= 1, got '$END_WAIT'"

bash "$ROOT/scripts/setup_env.sh" | grep -v "up to date" || true
# shellcheck source=env.sh
source "$ROOT/scripts/env.sh"

if [[ "$DESIGN" == list ]]; then mpd-sim --design list; exit 0; fi
[[ -n "$SCENARIO" ]] || SCENARIO="$(mpd-scenario default)"
SCENARIO_FILE="$(mpd-scenario path "$SCENARIO")" || exit 2
mpd-scenario check "$SCENARIO_FILE" >/dev/null || exit 2
mpd-scenario well "$WELL" >/dev/null || exit 2
NAME="$(basename "$SCENARIO_FILE" .yaml)"
[[ -n "$DURATION" ]] || DURATION="$(mpd-scenario duration "$SCENARIO_FILE")"
# ROS parses "-p x:=100" as an integer: pass floats as floats
float() { python3 -c 'import sys; v = float(sys.argv[1]); assert v > 0; print(repr(v))' "$1" \
    2>/dev/null || die "$2 must be a positive number, got '$1'"; }
DURATION="$(float "$DURATION" --duration)"
SCALE="$(float "$SCALE" --scale)"
[[ -n "$DOMAIN" ]] || DOMAIN=$((RANDOM % 100 + 1))
[[ "$DOMAIN" =~ ^[0-9]+$ && "$DOMAIN" -le 232 ]] || die "--domain must be 0..232"
export ROS_DOMAIN_ID="$DOMAIN"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
OUT="${OUT:-$ROOT/runs/$(date +%Y%m%d_%H%M%S)_$NAME}"
mkdir -p "$OUT/logs"
OUT="$(cd "$OUT" && pwd)"

echo "run_rig: $NAME, $MODE$([[ $MODE == free ]] && echo " x$SCALE"), ${DURATION} s," \
     "ROS_DOMAIN_ID=$DOMAIN, run folder $OUT"

declare -A PIDS=()
start() {  # start NAME CMD...: a node in its own process group, log to the run folder
    local name="$1"; shift
    setsid "$@" >"$OUT/logs/$name.log" 2>&1 &
    PIDS[$name]=$!
}
stop_all() {  # SIGTERM everything still running, then SIGKILL what has not exited in 10 s
    local name pid deadline=$((SECONDS + 10))
    for name in "${!PIDS[@]}"; do kill -TERM -- "-${PIDS[$name]}" 2>/dev/null || true; done
    for name in "${!PIDS[@]}"; do
        pid=${PIDS[$name]}
        while kill -0 "$pid" 2>/dev/null && [[ $SECONDS -lt $deadline ]]; do sleep 0.1; done
        if kill -0 "$pid" 2>/dev/null; then
            echo "run_rig: $name did not stop, killing it" >&2
            kill -KILL -- "-$pid" 2>/dev/null || true
        fi
        wait "$pid" 2>/dev/null || true
    done
}
INTERRUPTED=0
trap 'INTERRUPTED=1' INT TERM
trap 'stop_all' EXIT

if [[ -n "$NAMESPACE" ]]; then
    NAMESPACE="/${NAMESPACE#/}"
    [[ "$NAMESPACE" =~ ^/[A-Za-z][A-Za-z0-9_/]*$ ]] || die "--namespace must be a ROS name, got $NAMESPACE"
fi
# the processes, their arguments and their order come from the rig's one table
# (mpd_rig/processes/rig_plan.py, also behind launch/rig.launch.py and the tests' launcher)
PLAN=(--scenario-file "$SCENARIO_FILE" --mode "$MODE" --scale "$SCALE" --duration "$DURATION"
      --namespace "$NAMESPACE" --csv "$OUT/timeseries.csv" "${SPLIT[@]}")
[[ -n "$QUIET" ]] || PLAN+=(--progress)
[[ $RECORD -eq 0 ]] || PLAN+=(--bag "$OUT/bag")
for node in plant estimator controller; do
    [[ -n "$CONTROLLER" && $node == controller && -z "$CONTROLLER_PARAMS" ]] && continue
    PLAN+=(--params-file "$node" "${PARAMS[$node]}")
done
PLAN+=(--well-file "$WELL")
[[ -z "$CONTROLLER" ]] || PLAN+=(--controller "$CONTROLLER")
[[ -z "$DESIGN" ]] || PLAN+=(--design "$DESIGN")
[[ -z "$LIVE" ]] || PLAN+=(--live "$LIVE")
PLAN_TEXT="$(mpd-rig-plan "${PLAN[@]}")" || die "could not plan the rig"
while IFS=$'\t' read -r -a CMD; do
    start "${CMD[@]}"
done <<<"$PLAN_TEXT"
[[ $RECORD -eq 0 ]] || echo "run_rig: recording to $OUT/bag"
# the run's one observer (the recorder of a recorded run, else the monitor) writes the time
# series, prints progress and ends by itself with the run: show its log as it grows
OBSERVER=monitor
[[ -z "${PIDS[recorder]:-}" ]] || OBSERVER=recorder
tail -n +1 -F "$OUT/logs/$OBSERVER.log" 2>/dev/null &
TAIL=$!

# The plant ends the run: it exits 0 once its duration is reached (or it is stopped). A process
# that ends by itself with exit 0 is done, not dead, when the run ends too: the observer stops
# once the plant has left the graph and a controller of your own may stop on the end-of-run
# status, both while the plant's process may still be exiting. So such a process waits for the
# plant's exit 0 for END_WAIT s (--end-wait); without it, it ended before the run's end. Any
# other exit, at any time, is a death.
declare -A ENDED=()  # name -> SECONDS at its exit 0 while the plant was still running
STATUS=0
reap() {  # reap NAME: RC = the exit code of the exited process NAME, which leaves PIDS
    wait "${PIDS[$1]}" && RC=0 || RC=$?
    unset "PIDS[$1]"
}
died() {  # died NAME TEXT: report the process NAME as dead, with the end of its log
    echo "run_rig: $1 $2, see $OUT/logs/$1.log" >&2
    tail -n 5 "$OUT/logs/$1.log" >&2
    STATUS=1
}
while true; do
    if [[ $INTERRUPTED -eq 1 ]]; then
        echo "run_rig: interrupted, stopping"
        break
    fi
    if ! kill -0 "${PIDS[plant]}" 2>/dev/null; then
        reap plant
        if [[ $RC -ne 0 ]]; then
            for name in "${!ENDED[@]}"; do died "$name" "ended (exit 0) before the run's end"; done
            died plant "died (exit $RC)"
            break
        fi
        # the run is over: the observer finishes by itself; give it time to write
        for _ in $(seq 100); do
            kill -0 "${PIDS[$OBSERVER]:-}" 2>/dev/null || break
            sleep 0.1
        done
        # what has exited by itself since the run's end must have exited 0; the rest is stopped
        for name in "${!PIDS[@]}"; do
            kill -0 "${PIDS[$name]}" 2>/dev/null && continue
            reap "$name"
            [[ $RC -eq 0 ]] || died "$name" "died (exit $RC) after the run's end"
        done
        break
    fi
    for name in "${!PIDS[@]}"; do
        [[ $name == plant ]] && continue
        kill -0 "${PIDS[$name]}" 2>/dev/null && continue
        reap "$name"
        if [[ $RC -ne 0 ]]; then
            died "$name" "died (exit $RC)"
            break 2
        fi
        ENDED[$name]=$SECONDS
    done
    for name in "${!ENDED[@]}"; do
        if [[ $((SECONDS - ENDED[$name])) -ge $END_WAIT ]]; then
            died "$name" "ended (exit 0) but the plant did not end the run within $END_WAIT s"
            break 2
        fi
    done
    sleep 0.2
done
stop_all
PIDS=()
kill "$TAIL" 2>/dev/null || true
wait "$TAIL" 2>/dev/null || true
if [[ $INTERRUPTED -eq 1 ]]; then
    echo "run_rig: interrupted; partial time series in $OUT/timeseries.csv, logs in $OUT/logs"
    exit 130
fi
if [[ $STATUS -eq 0 && -s "$OUT/timeseries.csv" ]]; then
    echo "run_rig: done; time series in $OUT/timeseries.csv, logs in $OUT/logs"
    [[ $RECORD -eq 1 ]] && echo "run_rig: bag in $OUT/bag (mpd-bag info $OUT/bag)"
fi
exit $STATUS
