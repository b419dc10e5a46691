#!/usr/bin/env bash
# Mutation testing of the numerical cores (a report, not part of CI): mutmut over the modules of
# a target group, each mutant checked by the fast unit tests of the packages concerned
# (src/<pkg>/test only), then a per-module table killed / survived / timeout / equivalent and
# the kill rate killed / (all - documented equivalents). Exits 1 below 90 % (any group).
#
#   bash scripts/mutation.sh GROUP... [--incremental]
#     GROUP: numerics   src/mpd_common/mpd_common/{projection,discretize,batch}.py
#            plant      src/mpd_plant_sim/mpd_plant_sim/{hydraulics,plant,delay,telemetry}.py
#            estimator  src/mpd_estimator/mpd_estimator/{estimator,telemetry_correction}.py
#            controller src/mpd_l1_controller/mpd_l1_controller/{controller,adaptive_laws,lead,
#                       pi,limits,l1_norm,design_check,params,actuator_model,
#                       input_scaling}.py
#            actuator   src/mpd_l1_controller/mpd_l1_controller/actuator_model.py alone (the
#                       default design's predictor input; a short run)
#            scaling    src/mpd_l1_controller/mpd_l1_controller/input_scaling.py alone (the
#                       opt-in input_scaling: sqrt_dp; a short run)
#            delay      src/mpd_plant_sim/mpd_plant_sim/delay.py alone (the input delay, its
#                       vectorised batch branch; a short run)
#            all        the four above, one after the other
#     --incremental  keep mutmut's cache of the previous run of the group (mutants of unchanged
#                    lines are not re-tested while the tests are unchanged); default: fresh run
#
# Environment: MUTATION_TEST_TIMEOUT (s, default 5): a single test running longer fails
# (pytest-timeout), so a mutant that makes the code loop forever counts as killed.
# MUTATION_MIN_RATE (default 90). MUTATION_MAX_RERUNS (default 2), see below.
#
# How the mutants reach the tests. The packages are installed non-editable into .venv, so a
# mutant written into src/ would never be imported, and mutmut 2 (pinned below: it mutates a
# file in place and runs an arbitrary test command per mutant; mutmut 3 derives module names
# from paths under src/, which gives mpd_common.mpd_common.projection for this src/<pkg>/<pkg>
# layout, and needs a pyproject section) would report every mutant as survived. Instead each
# group runs in a scratch copy, build/mutation/<group>/, of the packages' sources and of the
# tests of the group; the test command puts build/mutation/<group>/src/<pkg> first on
# PYTHONPATH (ahead of site-packages) and sets MPD_ENV_SYNCED=1 (conftest.py must not
# reinstall .venv, which here would be pointless). Before mutating, the script checks (a) that
# every target module imports from the scratch copy under that environment, (b) that the
# tests pass on the unmodified copy and (c) that they FAIL on a deliberately broken copy of
# each target module (a raise appended), i.e. that they import exactly the files mutmut
# mutates. The working tree is never modified, so other work (and other engineers' test runs,
# which reinstall .venv from src/) never sees a mutant; a trap restores mutmut's in-place
# backups in the scratch copy anyway if the run is interrupted, so --incremental can go on.
#
# Since mutmut runs from a snapshot, a module changed in the working tree during the run is
# re-run (incrementally: only lines whose text changed are re-tested), at most
# MUTATION_MAX_RERUNS times.
#
# Documented equivalent mutants: the table between the markers in docs/mutation.md.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
MUTMUT_VERSION=2.5.1
TEST_TIMEOUT="${MUTATION_TEST_TIMEOUT:-5}"
MIN_RATE="${MUTATION_MIN_RATE:-90}"
MAX_RERUNS="${MUTATION_MAX_RERUNS:-2}"
PY_PACKAGES=(mpd_common mpd_plant_sim mpd_estimator mpd_l1_controller mpd_rig)

usage() { awk 'NR > 1 && /^#/ {sub(/^# ?/, ""); print; next} NR > 1 {exit}' "$0"; }
log() { printf '[mutation] %s\n' "$*"; }
die() { printf '[mutation] ERROR: %s\n' "$*" >&2; exit 2; }

# group -> "packages whose tests run per mutant" and "modules to mutate" (in this order)
group_tests() {
    case "$1" in
        numerics) echo mpd_common ;;
        plant|delay) echo mpd_plant_sim ;;
        estimator) echo mpd_estimator ;;
        controller|actuator|scaling) echo mpd_l1_controller ;;
    esac
}
group_modules() {
    case "$1" in
        numerics) printf 'src/mpd_common/mpd_common/%s.py\n' projection discretize batch ;;
        plant) printf 'src/mpd_plant_sim/mpd_plant_sim/%s.py\n' hydraulics plant delay telemetry ;;
        # telemetry_correction.py last: it is the module most likely to change during a run
        estimator) printf 'src/mpd_estimator/mpd_estimator/%s.py\n' estimator telemetry_correction ;;
        controller) printf 'src/mpd_l1_controller/mpd_l1_controller/%s.py\n' \
            controller adaptive_laws lead pi limits l1_norm design_check params actuator_model \
            input_scaling ;;
        actuator) echo src/mpd_l1_controller/mpd_l1_controller/actuator_model.py ;;
        scaling) echo src/mpd_l1_controller/mpd_l1_controller/input_scaling.py ;;
        delay) echo src/mpd_plant_sim/mpd_plant_sim/delay.py ;;
    esac
}

GROUPS_TO_RUN=()
INCREMENTAL=0
for arg in "$@"; do
    case "$arg" in
        numerics|plant|estimator|controller|actuator|scaling|delay) GROUPS_TO_RUN+=("$arg") ;;
        all) GROUPS_TO_RUN+=(numerics plant estimator controller) ;;
        --incremental) INCREMENTAL=1 ;;
        -h|--help) usage; exit 0 ;;
        *) usage >&2; die "unknown argument: $arg" ;;
    esac
done
[ "${#GROUPS_TO_RUN[@]}" -gt 0 ] || { usage >&2; die "no target group given"; }

[ -x "$ROOT/.venv/bin/python" ] || die ".venv missing: run bash scripts/setup_env.sh first"
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
export MPD_ENV_SYNCED=1

# ---- mutmut, pinned, in .venv only (not in requirements/: CI does not run this) -----------
if [ "$(python -c 'import mutmut; print(mutmut.__version__)' 2>/dev/null || true)" != "$MUTMUT_VERSION" ]; then
    log "installing mutmut==$MUTMUT_VERSION into .venv (not part of the lock) ..."
    # the lock as constraints: nothing already pinned in .venv may move
    python -m pip install -q -c "$ROOT/requirements/requirements.txt" "mutmut==$MUTMUT_VERSION" 2>&1 \
        | grep -v "is ignored: it is neither a file nor a directory" || true
    [ "$(python -c 'import mutmut; print(mutmut.__version__)')" = "$MUTMUT_VERSION" ] \
        || die "mutmut $MUTMUT_VERSION did not install"
fi

SCRATCH_BASE="$ROOT/build/mutation"
CURRENT_SCRATCH=""
restore_backups() {
    # mutmut 2 mutates in place and moves <file>.bak back after each mutant; put any pending
    # backup back (interrupt), so the scratch copy is pristine for --incremental
    [ -n "$CURRENT_SCRATCH" ] && [ -d "$CURRENT_SCRATCH/src" ] || return 0
    local bak
    while IFS= read -r -d '' bak; do
        mv -f "$bak" "${bak%.bak}"
    done < <(find "$CURRENT_SCRATCH/src" -name '*.py.bak' -print0)
}
SUMMARY="$(mktemp)"
cleanup() { restore_backups; rm -f "$SUMMARY"; }
trap cleanup EXIT
trap 'exit 130' INT TERM  # the EXIT trap restores

# Lay out (or refresh) the scratch copy of a group; the copies of the target modules are
# refreshed from the working tree, so mutmut's cache sees changed lines.
prepare_scratch() {
    local group=$1 dir=$2 pkg
    mkdir -p "$dir/src"
    for pkg in "${PY_PACKAGES[@]}"; do
        rm -rf "${dir:?}/src/$pkg"
        mkdir -p "$dir/src/$pkg"
        cp -r "$ROOT/src/$pkg/$pkg" "$dir/src/$pkg/$pkg"
    done
    for pkg in $(group_tests "$group"); do
        cp -r "$ROOT/src/$pkg/test" "$dir/src/$pkg/test"
    done
    find "$dir/src" -name __pycache__ -prune -exec rm -rf {} +
    # own pytest configuration: rootdir and confcutdir here, not the repository's (no
    # repository conftest.py, whose setup_env.sh run MPD_ENV_SYNCED=1 would skip anyway)
    cat > "$dir/pytest.ini" <<EOF
[pytest]
addopts = -p no:cacheprovider --import-mode=importlib -x -q --timeout=$TEST_TIMEOUT
EOF
    local pythonpath="" tests=""
    for pkg in "${PY_PACKAGES[@]}"; do pythonpath+="${pythonpath:+:}$dir/src/$pkg"; done
    for pkg in $(group_tests "$group"); do tests+=" src/$pkg/test"; done
    # mutmut counts exit code 1 as killed and anything else (collection error = 2, ...) as
    # survived: map every failure to 1
    cat > "$dir/run_tests.sh" <<EOF
#!/usr/bin/env bash
# generated by scripts/mutation.sh: the test command of each mutant
cd "$dir"
export PYTHONPATH="$pythonpath" MPD_ENV_SYNCED=1 PYTHONDONTWRITEBYTECODE=1
"$ROOT/.venv/bin/python" -m pytest$tests > "$dir/last_test_run.log" 2>&1 && exit 0
exit 1
EOF
    cat > "$dir/env.sh" <<EOF
export PYTHONPATH="$pythonpath" MPD_ENV_SYNCED=1 PYTHONDONTWRITEBYTECODE=1
EOF
}

module_name() { local m=${1#src/*/}; m=${m%.py}; echo "${m//\//.}"; }

# (a) import path, (b) green baseline, (c) red on a broken copy of each target module
sanity_checks() {
    local dir=$1; shift
    local f mod where
    for f in "$@"; do
        mod="$(module_name "$f")"
        where="$(cd "$dir" && source ./env.sh && python -c "import $mod as m; print(m.__file__)")" \
            || die "$mod does not import from the scratch copy"
        case "$where" in
            "$dir/$f") log "  $mod imports from $where" ;;
            *) die "$mod imports from $where, not the mutated copy $dir/$f" ;;
        esac
    done
    bash "$dir/run_tests.sh" || { tail -n 30 "$dir/last_test_run.log" >&2; die "the tests fail on the unmodified sources"; }
    log "  tests pass on the unmodified copy ($(tail -n 1 "$dir/last_test_run.log"))"
    for f in "$@"; do
        cp "$dir/$f" "$dir/$f.sanity"
        printf '\nraise RuntimeError("scripts/mutation.sh: deliberately broken copy")\n' >> "$dir/$f"
        local rc=0
        bash "$dir/run_tests.sh" || rc=$?
        mv -f "$dir/$f.sanity" "$dir/$f"
        [ "$rc" != 0 ] || die "the tests still pass with $f broken: they do not import the copy mutmut mutates"
    done
    log "  tests fail on a broken copy of each of the $# modules: they test the mutated files"
}

hash_modules() { (cd "$ROOT" && sha256sum "$@"); }

overall_rc=0
for group in "${GROUPS_TO_RUN[@]}"; do
    mapfile -t modules < <(group_modules "$group")
    dir="$SCRATCH_BASE/$group"
    log "group $group: ${modules[*]}"
    log "tests per mutant: $(for p in $(group_tests "$group"); do printf 'src/%s/test ' "$p"; done)"
    if [ "$INCREMENTAL" = 0 ]; then rm -rf "$dir"; fi
    runs=0
    while :; do
        before="$(hash_modules "${modules[@]}")"
        CURRENT_SCRATCH="$dir"
        restore_backups
        prepare_scratch "$group" "$dir"
        sanity_checks "$dir" "${modules[@]}"
        paths="$(IFS=,; echo "${modules[*]}")"
        testdirs="$(for p in $(group_tests "$group"); do printf 'src/%s/test,' "$p"; done)"
        log "mutmut $MUTMUT_VERSION run (1 worker) ..."
        t0=$SECONDS
        rc=0
        (cd "$dir" && mutmut run --paths-to-mutate "$paths" --tests-dir "${testdirs%,}" \
            --runner "bash $dir/run_tests.sh" --no-progress --simple-output) \
            > "$dir/mutmut_run.log" 2>&1 || rc=$?
        restore_backups
        # bit 1 = fatal error (the others: survivors, timeouts, suspicious)
        if [ $((rc & 1)) = 1 ]; then tail -n 30 "$dir/mutmut_run.log" >&2; die "mutmut failed (rc $rc)"; fi
        log "mutmut done in $((SECONDS - t0)) s (log: ${dir#"$ROOT"/}/mutmut_run.log)"
        after="$(hash_modules "${modules[@]}")"
        [ "$before" != "$after" ] || break
        runs=$((runs + 1))
        changed="$( (diff <(echo "$before") <(echo "$after") || true) \
            | sed -n 's/^> [0-9a-f]* *//p' | tr '\n' ' ')"
        if [ "$runs" -gt "$MAX_RERUNS" ]; then
            log "WARNING: $changed changed in the working tree during the run again; reporting the last snapshot"
            break
        fi
        log "$changed changed in the working tree during the run: re-running on the new sources"
    done
    CURRENT_SCRATCH=""
    grc=0
    python "$ROOT/scripts/mutation_report.py" --group "$group" --cache "$dir/.mutmut-cache" \
        --sources "$dir" --equivalents "$ROOT/docs/mutation.md" --min-rate "$MIN_RATE" \
        --summary "$SUMMARY" "${modules[@]}" || grc=$?
    [ "$grc" = 0 ] || overall_rc=1
    [ "$grc" -le 1 ] || die "the report failed"
done
if [ "${#GROUPS_TO_RUN[@]}" -gt 1 ]; then
    echo
    echo "== summary =="
    cat "$SUMMARY"
fi
exit "$overall_rc"
