#!/usr/bin/env bash
# Create (or reuse) a Python 3.13 virtual environment with a pinned ROSS, for the
# peer side of the side-by-side benchmark (benchmarks/ross_side.py).
#
# ROSS 3.x needs Python >= 3.13, newer than rotorsim's own interpreter, so it lives in
# its own venv outside the repository.
#
#   ROSS_VENV   where the venv goes   (default: $HOME/.cache/rotorsim-ross-venv)
#   ROSS_PYTHON the interpreter to use (default: pyenv's 3.13.x, else python3.13 on PATH)
#
# Idempotent: an existing venv with the pinned version is left as it is.
set -euo pipefail

ROSS_VERSION="3.1.0"
VENV="${ROSS_VENV:-$HOME/.cache/rotorsim-ross-venv}"

find_python() {
    if [[ -n "${ROSS_PYTHON:-}" ]]; then
        echo "$ROSS_PYTHON"; return
    fi
    if command -v pyenv >/dev/null 2>&1; then
        local root
        root="$(pyenv root)"
        local cand
        for cand in "$root"/versions/3.13*/bin/python3; do
            [[ -x "$cand" ]] && { echo "$cand"; return; }
        done
    fi
    if command -v python3.13 >/dev/null 2>&1; then
        command -v python3.13; return
    fi
    echo "setup_ross_env.sh: no Python 3.13 found; set ROSS_PYTHON" >&2
    exit 1
}

if [[ -x "$VENV/bin/python" ]] \
    && "$VENV/bin/python" -c "import sys; assert sys.version_info >= (3, 13)" 2>/dev/null \
    && [[ "$("$VENV/bin/python" -m pip show ross-rotordynamics 2>/dev/null \
            | sed -n 's/^Version: //p')" == "$ROSS_VERSION" ]]; then
    echo "ROSS $ROSS_VERSION already installed in $VENV"
    exit 0
fi

PYTHON="$(find_python)"
"$PYTHON" -c "import sys; assert sys.version_info >= (3, 13), sys.version" \
    || { echo "setup_ross_env.sh: $PYTHON is older than 3.13" >&2; exit 1; }

[[ -x "$VENV/bin/python" ]] || "$PYTHON" -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet "ross-rotordynamics==$ROSS_VERSION"
"$VENV/bin/python" -c "import ross; print('ROSS', ross.__version__, 'in', '$VENV')"
