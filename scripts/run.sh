#!/usr/bin/env bash
# One entry point that sets up a fresh machine and runs a quadgym job.
#   bash scripts/run.sh train [quadgym-train args...]   # default: configs/hover_ppo.yaml
#   bash scripts/run.sh test  [pytest args...]
#   bash scripts/run.sh bench                            # every script in benchmarks/
# Set-up: a virtual environment in .venv with the CPU build of PyTorch (pinned to the release
# whose CPU wheel ships with this machine image, so no multi-GB CUDA download) and quadgym
# installed editable with the extras the test suite needs (test, sweep, export, video, fleet), at
# the releases of constraints.txt. Re-runs skip the install while pyproject.toml and
# constraints.txt are unchanged.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${QUADGYM_VENV:-.venv}"
TORCH_SPEC="${QUADGYM_TORCH:-torch==2.13.0}"
PY="${PYTHON:-python3}"

stamp="$VENV/.quadgym-installed"
want="$(cat pyproject.toml constraints.txt | sha256sum | cut -d' ' -f1) $TORCH_SPEC"
if [ ! -x "$VENV/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "== setting up $VENV (python: $($PY --version 2>&1))"
    "$PY" -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --upgrade pip
    # Torch first and pinned: a bare 'torch' requirement would resolve to a CUDA build.
    "$VENV/bin/python" -m pip install --quiet "$TORCH_SPEC"
    "$VENV/bin/python" -m pip install --quiet -c constraints.txt -e ".[test,sweep,export,video,fleet]"
    echo "$want" > "$stamp"
fi
export MPLBACKEND=Agg

# Debian packages of the browser and window tests (tests/test_report.py, test_human_render.py):
# installed where missing and apt-get works; otherwise those tests skip, the set-up goes on.
test_system_packages() {
    local missing=()
    command -v chromium >/dev/null || missing+=(chromium)
    command -v Xvfb >/dev/null || missing+=(xvfb)
    [ "${#missing[@]}" -eq 0 ] && return 0
    command -v apt-get >/dev/null || return 0
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo -n"
    { $sudo apt-get update -qq && $sudo apt-get install -y -qq "${missing[@]}"; } >/dev/null 2>&1 \
        || echo "== could not install ${missing[*]}; the browser/window tests will skip" >&2
}

job="${1:-test}"
shift || true

# The Cortex-M4F cross-compiler for tests/test_c_export.py and benchmarks/bench_c_export.py,
# where apt-get can install it; without it those checks skip and say why.
if [ "$job" = test ] || [ "$job" = bench ]; then
    if ! command -v arm-none-eabi-gcc >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then
        { apt-get install -y -qq gcc-arm-none-eabi \
            || { apt-get update -qq && apt-get install -y -qq gcc-arm-none-eabi; }; } \
            >/dev/null 2>&1 || echo "== gcc-arm-none-eabi not installed: the Cortex-M4F build skips"
    fi
fi
case "$job" in
    train) exec "$VENV/bin/quadgym-train" "$@" ;;
    evaluate) exec "$VENV/bin/quadgym-evaluate" "$@" ;;
    test) test_system_packages; exec "$VENV/bin/python" -m pytest -q "$@" ;;
    lint) exec bash scripts/lint.sh "$VENV/bin/ruff" ;;
    bench) for b in benchmarks/*.py; do echo "== $b"; "$VENV/bin/python" "$b"; done ;;
    *) echo "unknown job '$job'; use train, evaluate, test, lint or bench" >&2; exit 2 ;;
esac
