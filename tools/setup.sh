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
if [ ${#need[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
python3 -m pip install -q --disable-pip-version-check -e '.[test]'
