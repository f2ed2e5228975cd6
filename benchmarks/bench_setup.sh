#!/usr/bin/env bash
# Set-up: the two ways workflow/scripts/setup.sh installs the Python packages, one after the
# other, each in a fresh virtual environment with an empty package cache (as on a new
# machine): pip resolving environment.txt (the fallback), and uv installing environment.lock
# as it is (--no-deps, pip's find-links handed over). Prints both wall times, their ratio, and
# whether both environments hold the same packages at the same versions.
#   bash benchmarks/bench_setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3.11}
links=${PIP_FIND_LINKS:-$(pip config get global.find-links 2>/dev/null || true)}
[ -n "$links" ] || { echo "pip has no find-links here: setup.sh uses pip alone"; exit 1; }
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

seconds() { local start=$(date +%s.%N); "$@" >/dev/null 2>&1; "$PYTHON" -c "print($(date +%s.%N) - $start)"; }
pip_way() {
    "$PYTHON" -m venv "$scratch/pip"
    PIP_CACHE_DIR="$scratch/pip-cache" "$scratch/pip/bin/python" -m pip install -q --upgrade pip
    PIP_CACHE_DIR="$scratch/pip-cache" "$scratch/pip/bin/python" -m pip install -q -r environment.txt
}
uv_way() {
    "$PYTHON" -m venv "$scratch/uv"
    PIP_CACHE_DIR="$scratch/uv-cache" "$scratch/uv/bin/python" -m pip install -q uv==0.13.8
    UV_CACHE_DIR="$scratch/uv-cache" "$scratch/uv/bin/uv" pip install -q --no-deps --compile-bytecode \
        --python "$scratch/uv/bin/python" --find-links "$links" -r environment.lock
}
packages() { "$1/bin/python" -m pip freeze --exclude-editable 2>/dev/null \
    | grep -v '^uv==' | tr 'A-Z_' 'a-z-' | sort; }

echo "load average $(cut -d' ' -f1 /proc/loadavg); $(nproc) cores"
pip_s=$(seconds pip_way)
uv_s=$(seconds uv_way)
printf 'pip, environment.txt resolved:  %6.1f s\n' "$pip_s"
printf 'uv, environment.lock as it is:  %6.1f s\n' "$uv_s"
printf 'ratio pip / uv:                 %6.2fx\n' "$("$PYTHON" -c "print($pip_s / $uv_s)")"
if diff <(packages "$scratch/pip") <(packages "$scratch/uv") >/dev/null; then
    echo "same packages and versions: yes ($(packages "$scratch/uv" | wc -l))"
else
    echo "same packages and versions: NO"; diff <(packages "$scratch/pip") <(packages "$scratch/uv") || true
fi
