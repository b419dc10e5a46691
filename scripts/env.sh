# shellcheck shell=bash
# Runtime environment of the MPD rig: `source scripts/env.sh` (bash).
# Puts .venv/bin on PATH and sets what ROS 2 (Kilted wheels in .venv) needs at run time.
# It does not build anything: scripts/setup_env.sh does, and sources this file at its end.
# Safe to source more than once. Does not change shell options.

MPD_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
MPD_VENV="${MPD_ROOT}/.venv"
export MPD_ROOT MPD_VENV

# Our venv is the (only) ament prefix: the ROS wheels, mpd_interfaces (cmake install) and the
# ament_python packages, all built by colcon, install share/, lib/ and the ament index there.
case ":${AMENT_PREFIX_PATH:-}:" in
    *":${MPD_VENV}:"*) ;;
    *) export AMENT_PREFIX_PATH="${MPD_VENV}${AMENT_PREFIX_PATH:+:${AMENT_PREFIX_PATH}}" ;;
esac
# The rig's executables live where colcon installs them and `ros2 run` looks: lib/<pkg>/.
for _mpd_dir in "${MPD_VENV}/bin" "${MPD_VENV}"/lib/mpd_rig "${MPD_VENV}"/lib/mpd_plant_sim \
    "${MPD_VENV}"/lib/mpd_estimator "${MPD_VENV}"/lib/mpd_l1_controller; do
    case ":${PATH}:" in
        *":${_mpd_dir}:"*) ;;
        *) export PATH="${_mpd_dir}:${PATH}" ;;
    esac
done
unset _mpd_dir
export VIRTUAL_ENV="${MPD_VENV}"

# Discovery stays on this machine (Kilted ignores ROS_LOCALHOST_ONLY). ROS_DOMAIN_ID is left to
# the caller (scripts/test.sh picks one per run when unset).
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# Fast DDS is the only RMW installed; say so explicitly.
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Participants announce themselves every 0.5 s (config/fastdds.xml): late-starting nodes match
# in well under a second instead of about 3 s. A profile of your own is left as it is.
export FASTDDS_DEFAULT_PROFILES_FILE="${FASTDDS_DEFAULT_PROFILES_FILE:-${MPD_ROOT}/config/fastdds.xml}"
# Console scripts and `python -u`-less nodes: flush log lines promptly when piped to files.
export PYTHONUNBUFFERED="${PYTHONUNBUFFERED:-1}"
