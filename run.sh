#!/usr/bin/env bash
# Quick start on a fresh machine (Python 3.11+ with pip and venv):
#   bash run.sh main   install into .venv, generate the URDF, validate it against the paper, export a page
#   bash run.sh test   install with the test and sim extras and run the whole test suite (notebooks included)
#   bash run.sh docs   (optional) build the documentation site into site/ (notebooks executed; docs/conf.py)
# Further arguments go to `phantom-description report`, to pytest or to sphinx.
set -euo pipefail
cd "$(dirname "$0")"
venv=.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
extras=test,fast  # fast: the compiled kernels (numba), tested in CI
[ "${1:-}" = test ] && extras=test,sim,fast,tools  # the tests also run the simulators and the other URDF tools
[ "${1:-}" = docs ] && extras=test,sim,fast,docs  # the site executes every notebook (simulators included)
stamp="$venv/.installed-${extras//,/-}-$(cat pyproject.toml | sha256sum | cut -c1-16)"
if [ ! -f "$stamp" ]; then
  "$venv/bin/python" -m pip install -q --upgrade pip
  "$venv/bin/python" -m pip install -q -e ".[$extras]"
  touch "$stamp"
fi
cmd=${1:-}
[ $# -gt 0 ] && shift
case "$cmd" in
  main) exec "$venv/bin/phantom-description" report "$@" ;;
  test) exec "$venv/bin/python" -m pytest --nbmake tests notebooks "$@" ;;
  docs) rm -rf site build/doctrees build/jupyter_execute docs/api/_generated
        exec "$venv/bin/python" -m sphinx -T -W -n --keep-going -b html -c docs -d build/doctrees . site "$@" ;;
  *) echo "usage: bash run.sh main|test|docs [args]" >&2; exit 2 ;;
esac
