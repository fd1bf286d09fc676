#!/usr/bin/env bash
# The Debian packages trl-ros needs from the system, checked by what they provide.
#
#   scripts/system_packages.sh PYTHON [--check-only]
#
# Prints nothing and exits 0 when all are there. Otherwise, as root with apt-get (and without --check-only) it
# installs them; else it prints the exact `apt-get install` line and exits 1. Used by scripts/setup.sh.
set -euo pipefail
PY=${1:?usage: system_packages.sh PYTHON [--check-only]}
CHECK_ONLY=0
[[ "${2:-}" == --check-only ]] && CHECK_ONLY=1
PYVER=$("$PY" -c 'import sys; print("%d.%d" % sys.version_info[:2])')

missing=()
need_cmd() { command -v "$1" >/dev/null 2>&1 || missing+=("$2"); }
need_lib() { ldconfig -p 2>/dev/null | grep -q "$1" || missing+=("$2"); }
need_cmd cmake cmake
need_cmd g++ g++
need_cmd make make
need_lib 'libEGL.so.1 ' libegl1              # MuJoCo's headless renderer (MUJOCO_GL=egl)
need_lib 'libEGL_mesa.so.0 ' libegl-mesa0    # the Mesa EGL vendor: software rendering with no GPU
need_lib 'libOpenGL.so.0 ' libopengl0
need_lib 'libgbm.so.1 ' libgbm1
compgen -G '/usr/lib/*/dri/swrast_dri.so' >/dev/null || missing+=(libgl1-mesa-dri)  # llvmpipe
"$PY" -c 'import venv, ensurepip' >/dev/null 2>&1 || missing+=("python$PYVER-venv")
[[ -f "$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')/Python.h" ]] || \
  missing+=("python$PYVER-dev")

(( ${#missing[@]} )) || exit 0
line="apt-get install -y --no-install-recommends ${missing[*]}"
if (( ! CHECK_ONLY )) && [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null 2>&1; then
  echo "trl setup: installing missing system packages: ${missing[*]}" >&2
  DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive $line >/dev/null || { echo "trl setup: error: this failed: $line" >&2; exit 1; }
  exit 0
fi
echo "trl setup: error: missing system packages. Install them with:
  sudo $line
then run this again." >&2
exit 1
