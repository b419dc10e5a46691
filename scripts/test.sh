#!/usr/bin/env bash
# Full check of the repository, as CI runs it (.ci/run): bootstrap/refresh .venv, lint, tests.
#   bash scripts/test.sh [pytest args...]     e.g. bash scripts/test.sh -k estimator -x
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

# build/refresh .venv, then take the runtime environment into this shell
# (not `source setup_env.sh`: a sourced script would see this script's pytest arguments)
bash "$ROOT/scripts/setup_env.sh"
source "$ROOT/scripts/env.sh"
export MPD_ENV_SYNCED=1  # tells conftest.py not to run setup_env.sh again

# test_hosts.py puts the nodes on hosts of their own (network namespaces, nftables faults):
# as root, install the two Debian packages it needs if they are missing
if [ "$(id -u)" = 0 ] && { ! command -v nft >/dev/null || ! command -v ip >/dev/null; } \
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
for p in src test scripts benchmarks conftest.py; do
    if [ -e "$p" ]; then lint+=("$p"); fi  # test/ is absent from a clone while it is empty
done
echo "[test] ruff check ${lint[*]}"
ruff check "${lint[@]}"

# One process by default. MPD_TEST_WORKERS=2 runs the suite on two pytest-xdist workers, one
# per core of the 2-core machines it is written for (about 40 % faster); the tests of a file
# stay on one worker (--dist loadfile: a module's fixtures, such as the colcon workspace or the
# network lab, are made once, and its rigs never run beside each other), and concurrent tests
# get domains of their own (test/conftest.py). Not the default: beside the other worker's load
# the free-running tests, which run on the wall clock, can be starved (README, "The two
# commands"). More workers: MPD_TEST_WORKERS=N (an -n given as an argument would run without
# --dist loadfile).
workers="${MPD_TEST_WORKERS:-0}"
[[ "$workers" =~ ^[0-9]+$ ]] || { echo "[test] MPD_TEST_WORKERS must be a number, got '$workers'" >&2; exit 2; }
xdist=()
[ "$workers" = 0 ] || xdist=(-n "$workers" --dist loadfile)
echo "[test] python -m pytest ${xdist[*]} $*"
rc=0
python -m pytest "${xdist[@]}" "$@" || rc=$?
if [ "$rc" = 5 ]; then
    echo "[test] FAILED: pytest collected no tests (exit 5)" >&2
    exit 1
fi
exit "$rc"
