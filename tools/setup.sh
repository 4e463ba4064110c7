#!/usr/bin/env bash
# Install what mocapviewer needs on a fresh Debian 12 / Python 3.11 machine.
#   system: Mesa's OpenGL/EGL (software rendering works without a GPU) and Xvfb for the GUI tests
#   python: the package (editable) with its test extras
set -euo pipefail
cd "$(dirname "$0")/.."
need=()
for pkg in libgl1 libegl1 libgl1-mesa-dri xvfb xauth; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
# a fresh Debian 12 has python3 but not pip
python3 -m pip --version >/dev/null 2>&1 || need+=(python3-pip)
if [ ${#need[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
# Debian's own python3 is "externally managed" (PEP 668): pip refuses to install into it
# unless told to; a venv's or pyenv's python is not, and needs nothing extra
pipflags=(-q --disable-pip-version-check)
if python3 -c 'import os, sys, sysconfig; sys.exit(not os.path.exists(os.path.join(sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED")))'; then
  pipflags+=(--break-system-packages)
fi
python3 -m pip install "${pipflags[@]}" -e '.[test]'
# compile the fast loaders (numba) now, so no later run pays the few seconds it takes
python3 -c "from mocapviewer.io.loader import warm_up; warm_up()"
# and the footskate clean-up's (the first path drag would wait ~8 s for them)
python3 -c "from mocapviewer.editing.footskate import warm_up; warm_up()"
