#!/usr/bin/env bash
# Full check of the repository, as CI runs it (.ci/run): bootstrap/refresh .venv, lint, tests.
#   bash scripts/test.sh [pytest args...]     e.g. bash scripts/test.sh -k estimator -x
#   bash scripts/test.sh --fast [pytest args...]
#       the fast tier, for the inner loop: the same set-up and lint, then in one pytest process
#       only the tests marked neither ros nor slow (pyproject.toml), i.e. the pure cores and the
#       short offline runs: no rclpy, no ROS processes or rigs, no colcon workspace build
#       (conftest.py marks a test taking a ROS domain and fails one that starts rclpy without
#       the marker), no long offline study. An -m of your own replaces "not ros and not slow".
#       Without --fast every test runs, as below.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
fast=0
if [ "${1:-}" = --fast ]; then
    fast=1
    shift
fi

# build/refresh .venv, then take the runtime environment into this shell
# (not `source setup_env.sh`: a sourced script would see this script's pytest arguments)
bash "$ROOT/scripts/setup_env.sh"
source "$ROOT/scripts/env.sh"
export MPD_ENV_SYNCED=1  # tells conftest.py not to run setup_env.sh again

# test_hosts.py puts the nodes on hosts of their own (network namespaces, nftables faults):
# as root, install the two Debian packages it needs if they are missing
# (not for the fast tier, which has no such test)
if [ "$fast" = 0 ] && [ "$(id -u)" = 0 ] \
        && { ! command -v nft >/dev/null || ! command -v ip >/dev/null; } \
        && command -v apt-get >/dev/null; then
    echo "[test] installing iproute2 and nftables (Debian packages) for test_hosts.py"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -qq --no-install-recommends iproute2 nftables >/dev/null 2>&1 || {
        apt-get update -qq >/dev/null && \
            apt-get install -y -qq --no-install-recommends iproute2 nftables >/dev/null; } \
        || echo "[test] could not install iproute2/nftables: test_hosts.py will say why" >&2
fi

# A DDS domain of this run's own unless the caller chose one (tests may still pick their own).
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( RANDOM % 100 + 1 ))}"
echo "[test] ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE"

lint=()
for p in src test scripts perf conftest.py; do
    if [ -e "$p" ]; then lint+=("$p"); fi  # test/ is absent from a clone while it is empty
done
echo "[test] ruff check ${lint[*]}"
ruff check "${lint[@]}"

if [ "$fast" = 1 ]; then
    echo "[test] fast tier: python -m pytest -m 'not ros and not slow' $*"
    exec python -m pytest -m "not ros and not slow" "$@"
fi

# Two phases. Phase 1 is every test but the wallclock ones (pyproject.toml's marker) on
# MPD_TEST_WORKERS pytest-xdist workers (default 2, one per core of the 2-core machines it is
# written for): the tests of a file stay on one worker (--dist loadfile: a module's fixtures,
# such as the colcon workspace, are made once, and its rigs never run beside each other), and
# concurrent tests get domains of their own (test/conftest.py). Phase 2 is the wallclock tests
# (free-running rigs, paced replays, wall-time waits) in one process: beside another worker's
# load at the same priority they were starved of the pace they test (docs/testing.md,
# "Phases and the `wallclock` marker"). So phase 1 runs at nice 10, phase 2 beside it at the normal priority, each with
# a ROS_DOMAIN_ID and a range of test domains of its own; phase 1's lines are prefixed
# "[phase 1]". MPD_TEST_WORKERS=0 or 1 runs the two phases one after the other in this
# process. An -m of your own replaces the phases' selection; an -n would run without loadfile.
workers="${MPD_TEST_WORKERS:-2}"
[[ "$workers" =~ ^[0-9]+$ ]] || { echo "[test] MPD_TEST_WORKERS must be a number, got '$workers'" >&2; exit 2; }
if [ "$workers" -le 1 ]; then
    echo "[test] phase 1 of 2: python -m pytest -m 'not wallclock' $*"
    rc1=0
    python -m pytest -m "not wallclock" "$@" || rc1=$?
    echo "[test] phase 2 of 2: python -m pytest -m wallclock $*"
    rc2=0
    python -m pytest -m wallclock "$@" || rc2=$?
else
    # test domains 101-200: phase 1 the first 70 (as many as its workers divide), phase 2 the
    # last 30; its base domain is the run's, phase 2's 50 further on
    first_size=$(( 70 - 70 % workers ))
    phase2_domain=$(( (ROS_DOMAIN_ID + 49) % 100 + 1 ))
    rcfile="$(mktemp)"
    echo "[test] phase 1 of 2 (nice 10, test domains 101-$((100 + first_size))): python -m pytest -n $workers --dist loadfile -m 'not wallclock' $*"
    echo "[test] phase 2 of 2 (beside it, ROS_DOMAIN_ID=$phase2_domain, test domains 171-200): python -m pytest -m wallclock $*"
    ( rc=0
      MPD_TEST_DOMAINS="101-$((100 + first_size))" nice -n 10 \
          python -m pytest -n "$workers" --dist loadfile -m "not wallclock" "$@" || rc=$?
      echo "$rc" > "$rcfile" ) 2>&1 | sed -u 's/^/[phase 1] /' &
    phase1=$!
    rc2=0
    ROS_DOMAIN_ID="$phase2_domain" MPD_TEST_DOMAINS=171-200 python -m pytest -m wallclock "$@" \
        || rc2=$?
    echo "[test] phase 2 done (exit $rc2); waiting for phase 1"
    wait "$phase1"
    rc1="$(cat "$rcfile")"
    rc1="${rc1:-1}"  # no code written: phase 1 was killed
    rm -f "$rcfile"
fi
codes=("$rc1" "$rc2")
# exit 5 is "no test collected": an error only when neither phase collected one
if [ "$rc1" = 5 ] && [ "$rc2" = 5 ]; then
    echo "[test] FAILED: pytest collected no tests (exit 5)" >&2
    exit 1
fi
for rc in "${codes[@]}"; do
    if [ "$rc" != 0 ] && [ "$rc" != 5 ]; then
        echo "[test] FAILED: phase exit codes ${codes[*]} (phase 1, phase 2)" >&2
        exit "$rc"
    fi
done
echo "[test] passed: phase exit codes ${codes[*]} (phase 1, phase 2)"
