#!/usr/bin/env bash
# Sets up the environment and runs every check: lint, types, tests.
set -euo pipefail
cd "$(dirname "$0")/.."
# fast: the compiled kernels, so that the tests compare them with the numpy reference
bash scripts/setup.sh test,docs,irsim,fast
echo "== ruff"
.venv/bin/ruff check .
echo "== mypy"
.venv/bin/mypy
echo "== pytest"
.venv/bin/pytest "$@"
