#!/usr/bin/env bash
# shellcheck disable=SC2030  # the exports below are meant for the setup subshell only
# Idempotent bootstrap of the MPD rig environment, from a fresh clone to a ready .venv:
#   1. .venv at the repo root with Python 3.11 (the ROS 2 Kilted wheels are cp311 only)
#   2. the exact lock requirements/requirements.txt (ROS wheels, numpy/scipy, bags, test tools)
#   3. rewrite of the wheel builder's interpreter paths in .venv/share/**/*.cmake
#   4. the workspace src/ built with colcon (colcon-core and colcon-ros from the lock): a plain,
#      merged install into .venv, so .venv is the install space (lib/<pkg>/ executables,
#      share/<pkg>, the ament index); build products under build/colcon
# Each stage keeps a stamp (hash of its inputs) in .venv/.mpd_stamps and is skipped when its
# inputs did not change: a run with nothing to do takes a second or two. A change of
# requirements.txt (or of this script's STAMP_VERSION) recreates .venv from scratch.
#
# Usage:  bash scripts/setup_env.sh [--force]     build/refresh
#         source scripts/setup_env.sh [--force]   the same, then leaves the runtime environment
#                                                 (scripts/env.sh) set in the calling shell
#         (from a script with arguments of its own, `bash setup_env.sh; source env.sh` instead:
#         a script sourced without arguments sees its caller's ones)
# --force rebuilds everything, .venv included. --no-recreate fails instead of (re)creating .venv
# (used from inside a running .venv python, see conftest.py).
# Environment: MPD_PYTHON=/path/to/python3.11 to choose the interpreter.

_mpd_setup_env() (
    set -euo pipefail

    # Bump to invalidate every stamp (recreates .venv) when this script's output changes.
    local STAMP_VERSION=2
    # The packages of src/, in build order (dependencies first).
    local PACKAGES=(mpd_interfaces mpd_common mpd_plant_sim mpd_estimator mpd_l1_controller mpd_rig)

    local ROOT VENV STAMPS BUILD T0
    ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
    VENV="$ROOT/.venv"
    STAMPS="$VENV/.mpd_stamps"
    BUILD="$ROOT/build"
    T0=$SECONDS
    local FORCE=0 NO_RECREATE=0
    for arg in "$@"; do
        case "$arg" in
            --force) FORCE=1 ;;
            --no-recreate) NO_RECREATE=1 ;;
            -h|--help) awk 'NR > 2 && /^#/ {print; next} NR > 2 {exit}' "${BASH_SOURCE[0]}"; return 0 ;;
            *) echo "setup_env.sh: unknown argument: $arg" >&2; return 2 ;;
        esac
    done

    log() { printf '[setup_env] %s\n' "$*"; }
    die() { printf '[setup_env] ERROR: %s\n' "$*" >&2; exit 1; }
    # pip prints a harmless warning per configured local index that is missing; drop it.
    vpip() {
        set +e
        "$VENV/bin/python" -m pip "$@" 2>&1 \
            | grep -v "is ignored: it is neither a file nor a directory"
        local rc=${PIPESTATUS[0]}
        set -e
        return "$rc"
    }
    # pip's configured package sources (pip config: files and PIP_* variables) as uv options:
    # index-url, extra-index-url and find-links, without local folders that do not exist
    # (pip warns about those and goes on; uv would stop)
    uv_index_args() {
        local key opt value src
        for key in index-url extra-index-url find-links; do
            case "$key" in
                index-url) opt=--index-url ;;
                extra-index-url) opt=--extra-index-url ;;
                find-links) opt=--find-links ;;
            esac
            value="$("$VENV/bin/python" -m pip config list 2>/dev/null \
                | sed -n "s/^[^.]*\.$key='\(.*\)'\$/\1/p" | tail -n 1)"
            for src in $value; do
                case "$src" in
                    file://*) [ -d "${src#file://}" ] || continue ;;
                    /*) [ -e "$src" ] || continue ;;
                esac
                printf '%s\n%s\n' "$opt" "$src"
            done
        done
    }
    # Hash of a file tree (paths + contents), without build products and tests.
    tree_hash() {
        local dir
        for dir in "$@"; do
            [ -d "$dir" ] || { echo "missing:$dir"; continue; }
            (cd "$dir" && find . \
                \( -name build -o -name '*.egg-info' -o -name __pycache__ -o -name '.*_cache' \
                   -o -path ./test \) -prune -o -type f ! -name '*.pyc' -print0 \
                | LC_ALL=C sort -z | xargs -0 -r sha256sum)
        done | sha256sum | cut -d' ' -f1
    }
    stamp_ok() { [ "$FORCE" = 0 ] && [ -f "$STAMPS/$1" ] && [ "$(cat "$STAMPS/$1")" = "$2" ]; }
    stamp_set() { mkdir -p "$STAMPS" && printf '%s\n' "$2" > "$STAMPS/$1"; }

    mkdir -p "$BUILD"
    # One setup at a time (e.g. two test runs started together).
    exec 9> "$BUILD/.setup_env.lock"
    if ! flock -n 9; then
        log "waiting for another setup_env.sh to finish ..."
        flock 9
    fi

    # ---- 1. Python 3.11 and the venv ------------------------------------------------------
    local REQ="$ROOT/requirements/requirements.txt"
    [ -f "$REQ" ] || die "missing $REQ"
    local REQ_HASH
    REQ_HASH="v$STAMP_VERSION-$(sha256sum "$REQ" | cut -d' ' -f1)"

    local venv_ok=0
    if [ -x "$VENV/bin/python" ] && [ -f "$VENV/pyvenv.cfg" ] \
        && stamp_ok location "$VENV" && stamp_ok requirements "$REQ_HASH"; then
        local home
        home="$(sed -n 's/^home *= *//p' "$VENV/pyvenv.cfg")"
        [ -x "$home/python3.11" ] && venv_ok=1
    fi

    if [ "$venv_ok" = 0 ] && [ "$NO_RECREATE" = 1 ]; then
        die ".venv must be (re)created (new requirements.txt, interpreter or location): run bash scripts/setup_env.sh"
    fi
    if [ "$venv_ok" = 0 ]; then
        local PY="" cand real
        for cand in "${MPD_PYTHON:-}" python3.11 python3 "$HOME"/.pyenv/versions/3.11*/bin/python3.11 \
            /usr/local/bin/python3.11 /usr/bin/python3.11; do
            [ -n "$cand" ] || continue
            real="$("$cand" -c 'import sys; print(sys.executable if sys.version_info[:2] == (3, 11) else "")' \
                2>/dev/null)" || continue
            if [ -n "$real" ]; then PY="$real"; break; fi
        done
        [ -n "$PY" ] || die "no Python 3.11 found (tried \$MPD_PYTHON, python3.11, python3, ~/.pyenv).
    The ROS 2 Kilted wheels are built for CPython 3.11 only. Install Python 3.11 (e.g. pyenv
    install 3.11.7) or point MPD_PYTHON at a python3.11 interpreter."
        "$PY" -c 'import venv, ensurepip' 2>/dev/null \
            || die "$PY lacks the venv/ensurepip modules (Debian: apt-get install python3.11-venv)"

        if [ -e "$VENV" ]; then
            log "recreating .venv (requirements, interpreter or location changed)"
            rm -rf "$VENV"
        fi
        rm -rf "$BUILD/mpd_interfaces" "$BUILD/colcon"
        log "creating .venv with $PY ($("$PY" -c 'import platform; print(platform.python_version())'))"
        "$PY" -m venv "$VENV"
        local pip_pin
        pip_pin="$(grep -iE '^pip==' "$REQ" || true)"
        if [ -n "$pip_pin" ]; then vpip install -q "$pip_pin"; fi
        # uv (pinned in the lock) installs the lock several times faster than pip: it downloads
        # in parallel. It is given pip's configured indexes and wheel folders, all searched for
        # each pin as pip does (uv's default takes a package from the first index that has
        # it); if it is unavailable or fails, pip installs the same lock.
        local n_pins uv_pin installed=0 uv_args=()
        mapfile -t uv_args < <(uv_index_args)
        n_pins="$(grep -cvE '^\s*(#|$)' "$REQ")"
        uv_pin="$(grep -iE '^uv==' "$REQ" || true)"
        if [ -n "$uv_pin" ] && vpip install -q "$uv_pin"; then
            log "installing $n_pins pinned packages from requirements/requirements.txt with uv (about 30 s) ..."
            if "$VENV/bin/uv" pip install --python "$VENV/bin/python" --no-deps --compile-bytecode \
                    --index-strategy unsafe-best-match --quiet "${uv_args[@]}" -r "$REQ"; then
                installed=1
            else
                log "uv could not install the lock (above): installing it with pip instead"
            fi
        fi
        if [ "$installed" = 0 ]; then
            log "installing $n_pins pinned packages from requirements/requirements.txt with pip (about 2 min) ..."
            vpip install -q --no-deps -r "$REQ"
        fi
        vpip check >/dev/null || { vpip check || true; die "the lock is inconsistent (pip check above): regenerate it with scripts/freeze_requirements.sh"; }
        stamp_set location "$VENV"
        stamp_set requirements "$REQ_HASH"
    else
        log "requirements up to date"
    fi

    # ---- 2. fix the wheel builder's paths in the exported CMake files ---------------------
    if ! stamp_ok cmake_paths "$REQ_HASH"; then
        local PYINC NPINC
        PYINC="$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
        NPINC="$("$VENV/bin/python" -c 'import numpy; print(numpy.get_include())')"
        [ -f "$PYINC/Python.h" ] || die "no Python.h in $PYINC (Python 3.11 development headers needed)"
        log "rewriting /opt/python/cp311-cp311 paths in .venv/share/**/*.cmake"
        { grep -rlZ --include='*.cmake' -e '/opt/python/cp311-cp311' "$VENV/share" || true; } \
            | xargs -0 -r sed -i \
                -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$NPINC#g" \
                -e "s#/opt/python/cp311-cp311/include/python3.11#$PYINC#g"
        if grep -rl --include='*.cmake' -e '/opt/python/' "$VENV/share" >/dev/null; then
            grep -rn --include='*.cmake' -e '/opt/python/' "$VENV/share" | head -5 >&2
            die "unexpected builder paths left in .venv/share/**/*.cmake (see above)"
        fi
        stamp_set cmake_paths "$REQ_HASH"
    fi

    # Build-time environment of the stages below (this function runs in a subshell; the
    # runtime environment is scripts/env.sh).
    export AMENT_PREFIX_PATH="$VENV"
    export CMAKE_PREFIX_PATH="$VENV"
    export PATH="$VENV/bin:$PATH"
    export VIRTUAL_ENV="$VENV"

    # ---- 3. the workspace: colcon build into .venv ----------------------------------------
    # Every package of src/ (mpd_interfaces with ament_cmake, the rest ament_python) is built
    # by colcon with a merged, plain (not symlink) install into .venv, the one ament prefix:
    # site-packages, share/<pkg>, lib/<pkg>/<executable> and the ament index, as a colcon
    # workspace's install space has them. Only packages whose inputs changed are rebuilt.
    local COLCON_BUILD="$BUILD/colcon" pkg h changed=() hashes=()
    for pkg in "${PACKAGES[@]}"; do
        [ -f "$ROOT/src/$pkg/package.xml" ] || die "missing src/$pkg/package.xml"
        if [ "$pkg" = mpd_rig ]; then
            # mpd_rig's setup.py also installs the repository-level config/ (share/mpd_rig/config)
            h="$REQ_HASH-$(tree_hash "$ROOT/src/$pkg" "$ROOT/config")"
        elif [ "$pkg" = mpd_common ]; then
            # and mpd_common's the well description (share/mpd_common/config/well.yaml)
            h="$REQ_HASH-$(tree_hash "$ROOT/src/$pkg")-$(sha256sum "$ROOT/config/well.yaml")"
        else
            h="$REQ_HASH-$(tree_hash "$ROOT/src/$pkg")"
        fi
        hashes+=("$h")
        if ! stamp_ok "$pkg" "$h" \
            || [ ! -f "$VENV/share/ament_index/resource_index/packages/$pkg" ]; then
            changed+=("$pkg")
            rm -f "$STAMPS/$pkg"
        fi
    done
    if [ "${#changed[@]}" -gt 0 ]; then
        local tool PURELIB
        PURELIB="$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
        for tool in cmake c++ make; do
            command -v "$tool" >/dev/null \
                || die "$tool not found: cmake, a C++ compiler and make are needed (Debian: apt-get install cmake g++ make)"
        done
        for pkg in "${changed[@]}"; do
            # Neither CMake nor setuptools removes what it installed before: drop the previous
            # install (its manifest or record), so removed messages and modules do not linger
            # in .venv; a Python package's modules go whole (a record rewritten by a later
            # build no longer names a module installed before it)
            local record
            for record in "$COLCON_BUILD/$pkg/install_manifest.txt" "$COLCON_BUILD/$pkg/install.log"; do
                if [ -f "$record" ]; then xargs -r -d '\n' rm -f < "$record"; fi
            done
            if [ -f "$ROOT/src/$pkg/setup.py" ]; then
                rm -rf "${PURELIB:?}/$pkg" "$PURELIB/$pkg"-*.egg-info
            fi
            # setuptools never prunes its build/lib: removed modules would be installed again
            rm -rf "${COLCON_BUILD:?}/$pkg/build"
        done
        log "colcon build ${changed[*]} (about 2 min, most of it the C and C++ type support of mpd_interfaces) ..."
        mkdir -p "$BUILD/logs"
        local blog="$BUILD/logs/colcon_build.log" t1=$SECONDS
        if ! (cd "$ROOT" && "$VENV/bin/colcon" --log-base "$COLCON_BUILD/log" build \
                --base-paths src --build-base "$COLCON_BUILD" --install-base "$VENV" \
                --merge-install --packages-select "${changed[@]}" \
                --cmake-args -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
                    "-DPython3_EXECUTABLE=$VENV/bin/python") > "$blog" 2>&1; then
            tail -n 40 "$blog" >&2
            die "colcon build of ${changed[*]} failed (full log: $blog, per package: $COLCON_BUILD/log/latest_build)"
        fi
        log "built in $((SECONDS - t1)) s"
    fi
    local i
    for i in "${!PACKAGES[@]}"; do
        pkg="${PACKAGES[$i]}"
        [ -f "$VENV/share/ament_index/resource_index/packages/$pkg" ] \
            && [ -f "$VENV/share/$pkg/package.xml" ] \
            || die "$pkg is not in the ament index of .venv after its build"
        stamp_set "$pkg" "${hashes[$i]}"
    done
    "$VENV/bin/python" -c 'from mpd_interfaces.msg import TopsideFrame; TopsideFrame()' \
        || die "mpd_interfaces was installed but does not import"
    if [ "${#changed[@]}" = 0 ]; then log "workspace up to date"; fi

    log "ready in $((SECONDS - T0)) s: source scripts/env.sh (or .venv/bin/python) to use it"
)

if (return 0 2>/dev/null); then
    # sourced: build, then leave the runtime environment in the caller's shell
    if _mpd_setup_env "$@"; then
        unset -f _mpd_setup_env
        # shellcheck source=scripts/env.sh
        source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
    else
        _mpd_rc=$?
        unset -f _mpd_setup_env
        return "$_mpd_rc"
    fi
else
    _mpd_setup_env "$@"
fi
