#!/usr/bin/env bash
# Optional side-by-side reference: JaxMARL's SMAX (jitted, CPU) in its own virtualenv under /tmp.
# It is never a dependency of depp-marl. Usage:
#   bash benchmarks/smax_reference.sh                  # creates /tmp/smax-venv, then runs smax_throughput.py
#   SMAX_VENV=/tmp/other bash benchmarks/smax_reference.sh --maps 3m --batch-sizes 64 512
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${SMAX_VENV:-/tmp/smax-venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  # CPU jax; jaxmarl 0.2.0 pulls its own requirements
  "$venv/bin/python" -m pip install --quiet "jax[cpu]" "jaxmarl==0.2.0"
fi
exec "$venv/bin/python" "$here/smax_throughput.py" "$@"
