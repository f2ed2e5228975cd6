#!/usr/bin/env bash
# Set up topgrasp from a clean clone: system library for open3d, a virtual environment with
# the pinned requirements, and the topgrasp package itself (editable). Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/../.."

# open3d links against libusb-1.0, which a fresh Debian machine lacks; LightGBM against
# OpenMP's libgomp, which most have.
missing=()
ldconfig -p | grep -q 'libusb-1.0.so.0' || missing+=(libusb-1.0-0)
ldconfig -p | grep -q 'libgomp.so.1' || missing+=(libgomp1)
if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
    else
        echo "topgrasp needs the system libraries ${missing[*]} (Debian: apt-get install ${missing[*]})" >&2
        exit 1
    fi
fi

PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null || PYTHON=python3
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -r environment.txt
.venv/bin/python -m pip install -q --no-deps -e .
echo "topgrasp is set up: activate with '. .venv/bin/activate'"
