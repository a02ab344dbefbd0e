#!/usr/bin/env bash
# Benchmark harness for the fish-strike NLP solved by CasADi + IPOPT.
#
# Usage: problems/benches/ipopt/run.sh [fish_ipopt.py arguments]
#
# Creates (once) a private virtual environment in .venv next to this script,
# installs the pinned packages below into it, then runs fish_ipopt.py with
# the given arguments. Runnable from any working directory.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="$HERE/.venv"
PYTHON="${PYTHON:-python3}"

# Pinned versions: change them together with the numbers in README.md.
CASADI_VERSION="3.8.2"
NUMPY_VERSION="2.4.6"
STAMP="casadi==$CASADI_VERSION numpy==$NUMPY_VERSION"

if [[ ! -x "$VENV/bin/python" ]] || [[ "$(cat "$VENV/.pinned" 2>/dev/null)" != "$STAMP" ]]; then
    echo "run.sh: setting up $VENV ($STAMP)" >&2
    "$PYTHON" -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
        "casadi==$CASADI_VERSION" "numpy==$NUMPY_VERSION"
    echo "$STAMP" >"$VENV/.pinned"
fi

exec "$VENV/bin/python" "$HERE/fish_ipopt.py" "$@"
