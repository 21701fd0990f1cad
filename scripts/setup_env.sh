#!/usr/bin/env bash
# Prepare (once) and enter the project's Python environment.
#
#   source scripts/setup_env.sh
#
# Idempotent and offline once prepared: the virtual environment (.venv, or
# $DLC_VENV) is created only when missing, packages are installed only when
# requirements/*.txt changed since the last install and the package itself
# (develop mode: `sim`, `controller`, ... on PATH) only when setup.py or
# setup.cfg changed (hash stamps in the venv).  Where rclpy is importable
# before the venv exists (a sourced ROS 2 Jazzy), the venv sees the system
# site-packages and the ROS wheels are not installed; that choice is read
# back from the venv afterwards (never re-detected from a shell where the
# venv, with its own rclpy wheels, is already active).

_dlc_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_dlc_venv="${DLC_VENV:-${_dlc_root}/.venv}"
_dlc_python="${DLC_PYTHON:-python3}"

# 1 if the venv uses the system's ROS (decided once, when it is created).
_dlc_system_ros() {
  if [ -f "${_dlc_venv}/pyvenv.cfg" ]; then
    grep -qiE '^include-system-site-packages *= *true' "${_dlc_venv}/pyvenv.cfg" \
      && echo 1 || echo 0
    return
  fi
  # PATH without this venv: its python would find the venv's own rclpy wheels.
  local path=":${PATH}:"
  path="${path//:${_dlc_venv}\/bin:/:}"
  path="${path#:}"; path="${path%:}"
  if PATH="${path}" "${_dlc_python}" -c 'import rclpy' >/dev/null 2>&1; then
    echo 1
  else
    echo 0
  fi
}

_dlc_setup() {
  local reqs=(requirements/python.txt requirements/dev.txt)
  local system_ros venv_flags=()
  system_ros="$(_dlc_system_ros)"
  if [ "${system_ros}" = 1 ]; then
    venv_flags+=(--system-site-packages)
  else
    reqs+=(requirements/ros-wheels.txt)
  fi
  if [ ! -x "${_dlc_venv}/bin/python" ]; then
    echo "[setup_env] creating ${_dlc_venv}" >&2
    "${_dlc_python}" -m venv "${venv_flags[@]}" "${_dlc_venv}" || return 1
  fi
  local pip=("${_dlc_venv}/bin/python" -m pip install -q --disable-pip-version-check)
  local stamp="${_dlc_venv}/.dlc_requirements.sha256"
  local want
  want="$(cd "${_dlc_root}" && cat "${reqs[@]}" | sha256sum | cut -d' ' -f1)-${system_ros}"
  if [ "$(cat "${stamp}" 2>/dev/null)" != "${want}" ]; then
    echo "[setup_env] installing ${reqs[*]}" >&2
    local args=()
    for r in "${reqs[@]}"; do args+=(-r "${_dlc_root}/${r}"); done
    "${pip[@]}" "${args[@]}" || return 1
    echo "${want}" > "${stamp}"
  fi
  # The package in develop mode: its executables in the venv, the code from the
  # PYTHONPATH below (so one venv serves several checkouts).
  local dev_stamp="${_dlc_venv}/.dlc_develop.sha256"
  want="$(cd "${_dlc_root}" && cat setup.py setup.cfg | sha256sum | cut -d' ' -f1)"
  if [ "$(cat "${dev_stamp}" 2>/dev/null)" != "${want}" ]; then
    echo "[setup_env] installing dlc_ros in develop mode" >&2
    (cd "${_dlc_root}" && "${pip[@]}" --no-deps --no-build-isolation -e .) || return 1
    echo "${want}" > "${dev_stamp}"
  fi
  return 0
}

# One set-up at a time per venv (several shells may source this at once).
if command -v flock >/dev/null 2>&1 && mkdir -p "${_dlc_venv}" 2>/dev/null; then
  exec {_dlc_lock_fd}>"${_dlc_venv}/.dlc_setup.lock"
  flock "${_dlc_lock_fd}"
fi
_dlc_status=0
_dlc_setup || _dlc_status=$?
if [ -n "${_dlc_lock_fd:-}" ]; then
  exec {_dlc_lock_fd}>&-
  unset _dlc_lock_fd
fi
if [ "${_dlc_status}" -ne 0 ]; then
  echo "[setup_env] set-up failed" >&2
  return 1 2>/dev/null || exit 1
fi

export VIRTUAL_ENV="${_dlc_venv}"
# Executables: the venv's bin, and lib/dlc_ros where setup.cfg puts console
# scripts for `ros2 run` (a develop install honours it too).
for _dlc_dir in "${_dlc_venv}/lib/dlc_ros" "${_dlc_venv}/bin"; do
  case ":${PATH}:" in
    *":${_dlc_dir}:"*) ;;
    *) export PATH="${_dlc_dir}:${PATH}" ;;
  esac
done
# The ROS wheels install their ament index into the venv prefix.
if [ -d "${_dlc_venv}/share/ament_index" ]; then
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":${_dlc_venv}:"*) ;;
    *) export AMENT_PREFIX_PATH="${_dlc_venv}${AMENT_PREFIX_PATH:+:${AMENT_PREFIX_PATH}}" ;;
  esac
fi
case ":${PYTHONPATH:-}:" in
  *":${_dlc_root}:"*) ;;
  *) export PYTHONPATH="${_dlc_root}${PYTHONPATH:+:${PYTHONPATH}}" ;;
esac
# Discovery stays on this host unless the user chose otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export MPLBACKEND="${MPLBACKEND:-Agg}"
unset _dlc_python _dlc_status _dlc_dir
unset -f _dlc_setup _dlc_system_ros
