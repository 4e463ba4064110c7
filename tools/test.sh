#!/usr/bin/env bash
# Install everything a fresh machine lacks, then run the whole test suite.
# The GUI tests start their own Xvfb (tests/conftest.py); rendering tests use EGL.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
python3 -m pytest -q -p no:cacheprovider "$@"
