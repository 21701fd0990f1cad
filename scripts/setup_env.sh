#!/usr/bin/env bash
# Prepare (once) and enter the project's Python environment.
#
#   source scripts/setup_env.sh
#
# Idempotent: the virtual environment (.venv, or $DLC_VENV) is created only
# when missing and packages are installed only when requirements/*.txt
# changed since the last install (a hash stamp in the venv).  Where rclpy is
# already importable (a sourced ROS 2 Jazzy), the venv sees the system
# site-packages and the ROS wheels are not installed.

_dlc_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_dlc_venv="${DLC_VENV:-${_dlc_root}/.venv}"
_dlc_python="${DLC_PYTHON:-python3}"

_dlc_setup() {
  local reqs=(requirements/python.txt requirements/dev.txt)
  local system_ros=0 venv_flags=()
  if "${_dlc_python}" -c 'import rclpy' >/dev/null 2>&1; then
    system_ros=1
    venv_flags+=(--system-site-packages)
  else
    reqs+=(requirements/ros-wheels.txt)
  fi
  if [ ! -x "${_dlc_venv}/bin/python" ]; then
    echo "[setup_env] creating ${_dlc_venv}" >&2
    "${_dlc_python}" -m venv "${venv_flags[@]}" "${_dlc_venv}" || return 1
  fi
  local stamp="${_dlc_venv}/.dlc_requirements.sha256"
  local want
  want="$(cd "${_dlc_root}" && cat "${reqs[@]}" | sha256sum | cut -d' ' -f1)-${system_ros}"
  if [ "$(cat "${stamp}" 2>/dev/null)" != "${want}" ]; then
    echo "[setup_env] installing ${reqs[*]}" >&2
    local args=()
    for r in "${reqs[@]}"; do args+=(-r "${_dlc_root}/${r}"); done
    "${_dlc_venv}/bin/python" -m pip install -q --disable-pip-version-check \
      "${args[@]}" || return 1
    echo "${want}" > "${stamp}"
  fi
  return 0
}

if ! _dlc_setup; then
  echo "[setup_env] set-up failed" >&2
  return 1 2>/dev/null || exit 1
fi

export VIRTUAL_ENV="${_dlc_venv}"
export PATH="${_dlc_venv}/bin:${PATH}"
# The ROS wheels install their ament index into the venv prefix.
if [ -d "${_dlc_venv}/share/ament_index" ]; then
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":${_dlc_venv}:"*) ;;
    *) export AMENT_PREFIX_PATH="${_dlc_venv}${AMENT_PREFIX_PATH:+:${AMENT_PREFIX_PATH}}" ;;
  esac
fi
export PYTHONPATH="${_dlc_root}${PYTHONPATH:+:${PYTHONPATH}}"
# Discovery stays on this host unless the user chose otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export MPLBACKEND="${MPLBACKEND:-Agg}"
unset _dlc_python
