#!/usr/bin/env bash
# reckon vs allantools: agreement golden values and the side-by-side speed comparison.
#
#   bash bench/allantools/run.sh golden   # remake golden.json (the agreement tests read it)
#   bash bench/allantools/run.sh speed    # time allantools and reckon on the same data
#
# Makes its own venv on first use, from the project's pinned Python stack
# (bench/requirements.txt, shared with bench/compare.sh, in bench/.venv or $RECKON_BENCH_VENV;
# bench/allantools/requirements.txt, the same allantools and scipy, where that file is absent).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
requirements=$root/bench/requirements.txt
[ -f "$requirements" ] || requirements=$here/requirements.txt
venv=${RECKON_BENCH_VENV:-$root/bench/.venv}
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import allantools, scipy" 2>/dev/null; then
    echo "run.sh: creating the Python environment in $venv ($requirements)" >&2
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$requirements"
fi
py="$venv/bin/python"

case "${1:-}" in
golden)
    (cd "$here" && "$py" golden.py "$here/golden.json")
    echo "wrote $here/golden.json"
    ;;
speed)
    out=$here/out
    mkdir -p "$out"
    echo "run.sh: building the reckon harness (cargo bench -p firmware --bench allan --no-run)" >&2
    bench=$(cd "$root" && cargo bench --quiet -p firmware --bench allan --no-run --message-format=json \
        | "$py" -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "allan" \
       and "bench" in m["target"]["kind"]:
        print(m["executable"])')
    [ -x "$bench" ] || { echo "run.sh: no allan bench binary" >&2; exit 1; }
    (cd "$here" && "$py" speed.py "$bench" "$out")
    ;;
*)
    echo "usage: bash bench/allantools/run.sh golden|speed" >&2
    exit 2
    ;;
esac
