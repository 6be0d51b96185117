#!/usr/bin/env bash
# Instructions per AHRS update: x-io Fusion (C, gcc -O2) against reckon's fusion_core::ahrs,
# on the same inputs, counted by valgrind's callgrind (repeatable on a busy machine).
#
#   bash bench/fusion-c/run.sh
#
# Fusion's C source comes from its PyPI source distribution (imufusion), fetched into a
# temporary directory at run time and never kept. Needs python3 (venv + pip), gcc, cargo and
# valgrind.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
fusion_version=1.3.3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for tool in python3 gcc cargo valgrind; do
    command -v "$tool" >/dev/null || { echo "run.sh: needs $tool" >&2; exit 1; }
done

echo "==> fetching Fusion's C source (imufusion $fusion_version sdist from PyPI)"
python3 -m venv "$work/venv"
"$work/venv/bin/pip" download --quiet --no-deps --no-binary imufusion \
    "imufusion==$fusion_version" -d "$work" >/dev/null
tar xzf "$work/imufusion-$fusion_version.tar.gz" -C "$work"
fusion="$work/imufusion-$fusion_version/Fusion"

echo "==> building the Fusion harness (gcc -O2)"
gcc -O2 -g -std=c99 -I"$fusion" "$here/harness.c" "$fusion"/*.c -lm -o "$work/fusion-harness"

echo "==> building reckon's harness (cargo bench profile: release + symbols)"
bin=$(cd "$root" && cargo bench -p fusion-core --bench orientation --no-run --message-format=json 2>/dev/null \
    | python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "orientation":
        print(m["executable"])')
[ -x "$bin" ] || { echo "run.sh: no orientation bench binary" >&2; exit 1; }

inputs="$work/inputs.csv"
RECKON_CALLGRIND=write RECKON_CALLGRIND_INPUTS="$inputs" "$bin" >/dev/null
updates=$(wc -l < "$inputs")

# Instructions inside one function (and what it calls) per update.
count() { # name axes command...
    local name=$1 axes=$2; shift 2
    local out="$work/callgrind.$name.$axes"
    valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect="*step$axes*" "$@" \
        > "$work/$name.$axes.log" 2>&1 || { cat "$work/$name.$axes.log" >&2; exit 1; }
    local total
    total=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$out")
    [ -n "$total" ] || total=$(sed -n 's/^totals: *\([0-9]*\).*/\1/p' "$out")
    echo $(( total / updates ))
}

echo "==> counting instructions over $updates updates (valgrind --tool=callgrind)"
f6=$(count fusion 6 "$work/fusion-harness" 6 "$inputs")
f9=$(count fusion 9 "$work/fusion-harness" 9 "$inputs")
r6=$(RECKON_CALLGRIND=6 RECKON_CALLGRIND_INPUTS="$inputs" count reckon 6 "$bin")
r9=$(RECKON_CALLGRIND=9 RECKON_CALLGRIND_INPUTS="$inputs" count reckon 9 "$bin")
grep -h "final" "$work"/*.log || true

printf '\n%-34s %10s %10s\n' "instructions per update" "6-axis" "9-axis"
printf '%-34s %10s %10s\n' "x-io Fusion $fusion_version (gcc -O2)" "$f6" "$f9"
printf '%-34s %10s %10s\n' "reckon fusion_core::ahrs::Ahrs" "$r6" "$r9"
if [ "$r6" -gt "$f6" ] || [ "$r9" -gt "$f9" ]; then
    echo "reckon's AHRS costs more than Fusion's" >&2
    exit 1
fi
