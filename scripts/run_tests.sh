#!/usr/bin/env bash
# The whole test suite, from a fresh clone: virtual environment, install, ruff, mypy, pytest.
# Usage: bash scripts/run_tests.sh [extra pytest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${COLMAP_HOLDOUT_VENV:-.venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
echo "== install (log: $VENV/install.log)"
if ! "$VENV/bin/python" -m pip install -q --disable-pip-version-check -e ".[test]" > "$VENV/install.log" 2>&1; then
  cat "$VENV/install.log"
  exit 1
fi
# The HTML report test renders pages in headless Chromium. Under CI=true it must run: CI installs
# Debian's package, a failed install stops here, and the test fails (not skips) without a browser.
# Elsewhere the test skips and says why.
if [ "${CI:-}" = "true" ] && ! command -v chromium >/dev/null 2>&1 && ! command -v chromium-browser >/dev/null 2>&1; then
  echo "== install chromium (CI)"
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "run_tests.sh: error: CI=true: no chromium and no apt-get to install it (the report test needs it)" >&2
    exit 1
  fi
  if ! (apt-get update -qq && apt-get install -y -qq chromium) > "$VENV/apt.log" 2>&1; then
    cat "$VENV/apt.log"
    echo "run_tests.sh: error: CI=true: chromium could not be installed (log above; the report test needs it)" >&2
    exit 1
  fi
fi
echo "== ruff"
"$VENV/bin/ruff" check colmap_holdout tests scripts benchmarks
echo "== mypy"
"$VENV/bin/mypy" colmap_holdout
echo "== docs (mkdocs build --strict: a broken link or anchor fails)"
DOCS_SITE="$(mktemp -d)"
NO_MKDOCS_2_WARNING=1 "$VENV/bin/mkdocs" build --strict -q -d "$DOCS_SITE"
rm -rf "$DOCS_SITE"
echo "== pytest"
# Each worker owns one core: numpy's BLAS and OpenMP single-threaded there (on 2 cores, two
# workers with two spinning BLAS threads each took 7 min 15 s; single-threaded, 5 min 17 s).
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}" \
       MKL_NUM_THREADS="${MKL_NUM_THREADS:-1}"
# One worker per core (pytest-xdist), tests dealt out one by one; a module with costly
# module-scoped fixtures is marked xdist_group and runs on one worker, so they are built once.
# The 15 slowest tests are listed at the end.
"$VENV/bin/python" -m pytest -q -p no:cacheprovider -n auto --dist loadgroup --durations=15 "$@"
