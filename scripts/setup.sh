#!/usr/bin/env bash
# trl-ros setup: one idempotent step from a fresh clone to a built, sourceable workspace.
#
#   scripts/setup.sh            set up what is missing or stale, then print one status line
#   scripts/setup.sh --force    rebuild the venv and the workspace from scratch
#   scripts/setup.sh --relock   re-resolve requirements.in into requirements.lock (maintainers)
#
# Two modes, chosen automatically:
#   sourced  ROS 2 Jazzy is already sourced (ROS_DISTRO=jazzy and rclpy imports): a venv on top of it
#            (--system-site-packages) gets only the non-ROS packages of requirements-sourced.txt.
#   wheels   no ROS install: a venv holds the exact pins of requirements.lock, the ros-jazzy-* wheels among
#            them, and becomes the ROS prefix (AMENT_PREFIX_PATH, CMAKE_PREFIX_PATH).
#
# What it leaves: .venv/current -> .venv/envs/<key> (the venv), ros2_ws/install (colcon), and env.sh, the one
# file to source. Nothing is written outside the repository, the venv and pip's cache.
#
# Crash safety: a venv is built in its own folder .venv/envs/<key> and only marked complete (.complete) and
# pointed to by .venv/current once it is whole; env.sh is replaced atomically; the workspace stamp is
# written only after colcon succeeds. Ctrl-C or a full disk at any point leaves the previous environment in
# use, and the next run sees the unfinished parts as stale and redoes them.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV_DIR="$ROOT/.venv"
WS="$ROOT/ros2_ws"
PACKAGES=(trl_msgs trl_common trl_sim trl_learning trl_tools trl_driver_template)
SUPPORTED_PYTHONS="3.10 3.11 3.12 3.13"   # the ros-jazzy-* wheels exist for cp310-cp313
# Bump when the way a venv is made changes, so that old venvs are rebuilt.
RECIPE_VERSION=1

FORCE=0
RELOCK=0
for arg in "$@"; do
  case "$arg" in
    --force) FORCE=1 ;;
    --relock) RELOCK=1 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$arg' (try --help)" >&2; exit 2 ;;
  esac
done

say() { echo "trl setup: $*" >&2; }
die() { echo "trl setup: error: $*" >&2; exit 1; }
t0=$(date +%s%N)

mkdir -p "$VENV_DIR/envs"
# One setup at a time (e.g. `./trl test` and `./trl health` started together).
exec 9>"$VENV_DIR/.setup.lock"
flock 9

# ---------------------------------------------------------------------------------------------- mode
MODE=wheels
# "Sourced" means a Jazzy install outside this repository (e.g. /opt/ros/jazzy). Our own env.sh also sets
# ROS_DISTRO=jazzy, so the rclpy that python3 finds must not come from this repository's venv.
rclpy_file=$(python3 -c "import rclpy; print(rclpy.__file__)" 2>/dev/null || true)
rclpy_real=$( [[ -n "$rclpy_file" ]] && realpath "$rclpy_file" || true)
if [[ "${ROS_DISTRO:-}" == "jazzy" && -n "$rclpy_file" && "$rclpy_real" != "$(realpath "$VENV_DIR")"/* ]]; then
  MODE=sourced
elif [[ "${ROS_DISTRO:-}" == "jazzy" && -n "$rclpy_file" ]]; then
  :  # our own venv is active: stay in wheels mode
elif [[ -n "${ROS_DISTRO:-}" ]]; then
  say "ROS_DISTRO=$ROS_DISTRO is sourced but trl-ros targets jazzy; using the pip wheels instead"
fi

# -------------------------------------------------------------------------------------------- python
pick_python() {
  local candidates=()
  if [[ -n "${TRL_PYTHON:-}" ]]; then candidates=("$TRL_PYTHON")
  elif [[ "$MODE" == sourced ]]; then candidates=(python3)  # must be the interpreter ROS was built for
  else candidates=(python3.11 python3.12 python3.10 python3.13 python3); fi  # 3.11 first: torch's CPU wheel is on disk for it
  for py in "${candidates[@]}"; do
    command -v "$py" >/dev/null 2>&1 || continue
    local ver
    ver=$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null) || continue
    for ok in $SUPPORTED_PYTHONS; do
      if [[ "$ver" == "$ok" ]]; then command -v "$py"; return 0; fi
    done
    echo "trl setup: $py is Python $ver; trl-ros supports Python $SUPPORTED_PYTHONS (ros-jazzy wheels cp310-cp313)" >&2
  done
  return 1
}
PY=$(pick_python) || die "no supported Python found. trl-ros needs Python ${SUPPORTED_PYTHONS// /, } (the ros-jazzy-* wheels are built for cp310-cp313). Install one (Debian/Ubuntu: apt-get install python3.11 python3.11-venv) or point TRL_PYTHON at it."
PYVER=$("$PY" -c 'import sys; print("%d.%d.%d" % sys.version_info[:3])')

# ----------------------------------------------------------------------------------- system packages
"$ROOT/scripts/system_packages.sh" "$PY" || exit 1

# ---------------------------------------------------------------------------------------------- venv
if [[ "$MODE" == wheels ]]; then REQS="$ROOT/requirements.lock"; else REQS="$ROOT/requirements-sourced.txt"; fi
hash_of() { sha256sum "$@" | sha256sum | cut -c1-16; }
VENV_KEY="$MODE-py$PYVER-$( { echo "$RECIPE_VERSION"; cat "$REQS" "$ROOT/requirements-nodeps.txt" "$ROOT/scripts/fix_ros_wheel_cmake.py"; } | sha256sum | cut -c1-16)"
VENV="$VENV_DIR/envs/$VENV_KEY"

if (( RELOCK )); then
  tmp=$(mktemp -d)
  "$PY" -m venv "$tmp/v"
  "$tmp/v/bin/pip" install -q -r "$ROOT/requirements.in"
  { sed -n '1,2p' "$ROOT/requirements.lock"; "$tmp/v/bin/python" "$ROOT/scripts/freeze_lock.py"; } \
    > "$ROOT/requirements.lock.new"
  mv "$ROOT/requirements.lock.new" "$ROOT/requirements.lock"
  rm -rf "$tmp"
  say "requirements.lock re-resolved; run setup.sh again to build with it"
  exit 0
fi

if (( FORCE )) || [[ ! -f "$VENV/.complete" ]]; then
  rm -rf "$VENV"
  say "building venv $VENV_KEY with $PY ($MODE mode; a minute or two)"
  venv_args=()
  [[ "$MODE" == sourced ]] && venv_args+=(--system-site-packages)
  "$PY" -m venv "${venv_args[@]}" "$VENV"
  "$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
  "$VENV/bin/python" -m pip install -q -r "$REQS" || die "pip install -r $REQS failed (see above); the previous environment is still in use"
  # Packages used for their data only (the Mario ROM), without the dependencies they declare (requirements-nodeps.txt)
  "$VENV/bin/python" -m pip install -q --no-deps -r "$ROOT/requirements-nodeps.txt" \
    || die "pip install --no-deps -r requirements-nodeps.txt failed (see above); the previous environment is still in use"
  if [[ "$MODE" == wheels ]]; then
    "$VENV/bin/python" "$ROOT/scripts/fix_ros_wheel_cmake.py" "$VENV" >&2
  fi
  touch "$VENV/.complete"
fi

# ----------------------------------------------------------------------------------------- workspace
ros_env() {
  # The environment colcon and the nodes need, for this mode.
  if [[ "$MODE" == wheels ]]; then
    export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
    export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
  fi
  export PATH="$VENV/bin:$PATH"
}
mkdir -p "$WS/src"
for p in "${PACKAGES[@]}"; do
  [[ -e "$WS/src/$p" ]] || ln -s "../../$p" "$WS/src/$p"
done
# tf2_msgs (the sim node's /tf): no wheel exists, so wheels mode builds vendor/tf2_msgs (TFMessage, Jazzy's
# definition); a full Jazzy install has the real package, and the workspace must not shadow it.
if [[ "$MODE" == wheels ]]; then
  [[ -e "$WS/src/tf2_msgs" ]] || ln -s ../../vendor/tf2_msgs "$WS/src/tf2_msgs"
  PACKAGES+=(vendor/tf2_msgs)
else
  rm -f "$WS/src/tf2_msgs"
fi
# The build's inputs: every file's path (a new module, config or launch file needs new install symlinks), and the
# content of everything but Python sources. With --symlink-install an edited .py (setup.py aside) is live at
# once, so editing code never costs a rebuild.
WS_KEY="$VENV_KEY-$(cd "$ROOT" && {
  find "${PACKAGES[@]}" -type f ! -name '*.pyc' ! -path '*/__pycache__/*' ! -path '*/.pytest_cache/*' | sort
  find "${PACKAGES[@]}" -type f \( ! -name '*.py' -o -name setup.py \) ! -name '*.pyc' ! -path '*/__pycache__/*' \
    ! -path '*/.pytest_cache/*' -print0 | sort -z | xargs -0 sha256sum
} | sha256sum | cut -c1-16)"
STAMP="$WS/install/.trl-build-stamp"
if (( FORCE )) || [[ ! -f "$STAMP" ]] || [[ "$(cat "$STAMP")" != "$WS_KEY" ]]; then
  # Nodes of this workspace that run keep the message types they loaded; nodes started after the rebuild load
  # the new ones (a training's final evaluation then cannot read its own sim nodes' task spec if a .msg changed).
  running=$(pgrep -f -- "$WS/install/" | tr '\n' ' ' || true)
  if [[ -n "${running// /}" ]]; then
    say "warning: rebuilding ros2_ws while processes of this workspace run (pids ${running% }): a training of this"
    say "  checkout keeps its old message types; its later node starts get the new ones"
  fi
  say "building ros2_ws with colcon"
  rm -f "$STAMP"
  (
    ros_env
    cd "$WS"
    colcon_log="$WS/log/setup-colcon.log"
    mkdir -p "$WS/log"
    # TRL_COLCON: another colcon executable (the setup tests put a stand-in here to check the stamp logic
    # without a real build).
    if ! "${TRL_COLCON:-colcon}" build --symlink-install --event-handlers console_cohesion- \
        --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF >"$colcon_log" 2>&1; then
      tail -n 40 "$colcon_log" >&2
      die "colcon build failed; full log: $colcon_log"
    fi
  )
  echo "$WS_KEY" > "$STAMP.tmp" && mv "$STAMP.tmp" "$STAMP"
fi

# ------------------------------------------------------------------------------------------- env.sh
ENV_FILE="$ROOT/env.sh"
cat > "$ENV_FILE.tmp" <<EOF
# Generated by scripts/setup.sh ($MODE mode). Source it: . env.sh
# venv + ros2_ws/install/setup.bash + the venv on AMENT_PREFIX_PATH + headless MuJoCo + loopback-only DDS.
_trl_root="$ROOT"
. "\$_trl_root/.venv/current/bin/activate"
EOF
if [[ "$MODE" == wheels ]]; then
  cat >> "$ENV_FILE.tmp" <<'EOF'
# The venv is the ROS prefix: the ros-jazzy-* wheels install share/ and lib/ there.
case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
case ":${CMAKE_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
export ROS_DISTRO=jazzy ROS_VERSION=2 ROS_PYTHON_VERSION=3
EOF
fi
cat >> "$ENV_FILE.tmp" <<'EOF'
# colcon's setup.bash prepends the workspace packages (and their lib/ to LD_LIBRARY_PATH).
. "$_trl_root/ros2_ws/install/setup.bash"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-$MUJOCO_GL}"
# DDS network exposure (docs/network.md). Default: every DDS socket on 127.0.0.1, by the Fast DDS profile below
# (FASTRTPS_* is the name Fast DDS 2.x reads, FASTDDS_* the 3.x one) with discovery left to it (SYSTEM_DEFAULT:
# LOCALHOST would make rmw_fastrtps add a UDP transport of its own, on all interfaces). TRL_NETWORK=multi-host,
# set before sourcing, leaves the profile out and discovers on the subnet (or, with LOCALHOST and ROS_STATIC_PEERS,
# only the named hosts). A profile or a range the user set is kept.
_trl_profile="$_trl_root/trl_tools/config/fastdds_loopback.xml"
if [ "${TRL_NETWORK:-loopback}" = multi-host ]; then
  # Undo what an earlier `. env.sh` (loopback) in this shell set, nothing the user set.
  if [ "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" = "$_trl_profile" ]; then
    unset FASTRTPS_DEFAULT_PROFILES_FILE
    [ "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" = SYSTEM_DEFAULT ] && unset ROS_AUTOMATIC_DISCOVERY_RANGE
  fi
  [ "${FASTDDS_DEFAULT_PROFILES_FILE:-}" = "$_trl_profile" ] && unset FASTDDS_DEFAULT_PROFILES_FILE
  export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-SUBNET}"
else
  export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_trl_profile}"
  export FASTDDS_DEFAULT_PROFILES_FILE="${FASTDDS_DEFAULT_PROFILES_FILE:-$FASTRTPS_DEFAULT_PROFILES_FILE}"
  if [ "$FASTRTPS_DEFAULT_PROFILES_FILE" != "$_trl_profile" ]; then
    export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"  # a profile of the user's
  elif [ "${ROS_AUTOMATIC_DISCOVERY_RANGE:-SYSTEM_DEFAULT}" != LOCALHOST ]; then
    export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-SYSTEM_DEFAULT}"
  else
    echo "env.sh: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST makes rmw_fastrtps add a UDP transport on all interfaces" \
      "next to the loopback profile; unset it to keep DDS on 127.0.0.1 (docs/network.md)" >&2
  fi
fi
unset _trl_root _trl_profile
EOF
mv "$ENV_FILE.tmp" "$ENV_FILE"

# Switch to the new venv only now that it is whole and the workspace built against it.
if [[ "$(readlink "$VENV_DIR/current" 2>/dev/null)" != "envs/$VENV_KEY" ]]; then
  ln -sfn "envs/$VENV_KEY" "$VENV_DIR/current.tmp"
  mv -Tf "$VENV_DIR/current.tmp" "$VENV_DIR/current"
fi
# Drop venvs that are no longer current (an older lock, an unfinished build).
for old in "$VENV_DIR"/envs/*; do
  [[ "$old" == "$VENV" ]] || rm -rf "$old"
done

ms=$(( ($(date +%s%N) - t0) / 1000000 ))
say "ready ($MODE mode, Python $PYVER, $((ms / 1000)).$(printf '%03d' $((ms % 1000))) s). Source it with: . $ENV_FILE"
