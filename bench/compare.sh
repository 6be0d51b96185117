#!/usr/bin/env bash
# reckon side by side with the Python tools the lab relies on, on the same machine and the
# same data, in one command:
#
#   bash bench/compare.sh            # everything (about 10 minutes on a loaded 2-core machine)
#   bash bench/compare.sh --quick    # fewer repeats, no Allan and no filterpy cross-check
#
# 1. Creates a virtual environment from bench/requirements.txt (pinned filterpy, allantools,
#    imufusion, numpy) in bench/.venv, or in $RECKON_BENCH_VENV, on first use.
# 2. Writes the shared inputs (bench/compare.py gen): Kalman measurements and an AHRS motion
#    with magnetometer.
# 3. Times each tool and reckon's equivalent (fusion-core/benches/compare.rs) on them: best
#    of several runs, in CPU time of the running thread (wall-clock time on a loaded machine
#    also counts the waits for a core), and prints the ratios. Allan deviation against
#    allantools is the Allan owner's bash bench/allantools/run.sh speed, called here.
# 4. Counts instructions per update with valgrind --tool=callgrind (repeatable on a busy
#    machine): reckon's Kalman steps, seed presets, ZUPT detector and default estimator; the
#    same filterpy and imufusion calls (CPython, from the difference of two step counts); and
#    the AHRS against x-io Fusion's C library compiled with gcc -O2 (bench/fusion-c/run.sh).
# 5. Checks the issue's targets and says which are met.
#
# Needs python3 (venv, pip), cargo, valgrind and gcc. Exits non-zero only when something
# fails to run; a missed target is reported in the table.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
quick=0
[ "${1:-}" = "--quick" ] && quick=1
repeats=$(( quick ? 3 : 7 ))

for tool in python3 cargo valgrind gcc; do
    command -v "$tool" >/dev/null || { echo "compare.sh: needs $tool" >&2; exit 1; }
done

step() { printf '==> %s\n' "$*" >&2; }

venv=${RECKON_BENCH_VENV:-$here/.venv}
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import filterpy, allantools, imufusion' 2>/dev/null; then
    step "creating the Python environment in $venv (bench/requirements.txt)"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/requirements.txt"
fi
py=$venv/bin/python
export PYTHONHASHSEED=0

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
data=$work/data
step "writing the shared inputs (bench/compare.py gen)"
"$py" "$here/compare.py" gen "$data"

step "building reckon's harness (cargo bench -p fusion-core --bench compare --no-run)"
harness=$(cd "$root" && cargo bench --quiet -p fusion-core --bench compare --no-run --message-format=json 2>/dev/null \
    | "$py" -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "compare":
        print(m["executable"])')
[ -x "$harness" ] || { echo "compare.sh: no compare bench binary" >&2; exit 1; }

results=$work/results.txt
: > "$results"
record() { grep '^result ' | tee -a "$results" >&2 || true; }

step "timing (best of $repeats, CPU time): $(uptime | sed 's/.*load average/load average/')"
for task in kf3 kf9 ahrs; do
    "$py" "$here/compare.py" time "$task" "$data" "$repeats" | record
    "$harness" time "$task" "$data" "$repeats" | record
done
"$harness" time estimator "$data" "$repeats" | record

# Allan deviation: the Allan owner's side-by-side (octave taus on 1.8e6 samples, every tau on
# 2e5; allantools' taus=all takes about half a minute), CPU times taken into the table.
allan_out=$work/allantools-speed.txt
if [ "$quick" -eq 0 ]; then
    step "Allan vs allantools: bash bench/allantools/run.sh speed"
    if RECKON_BENCH_VENV=$venv bash "$here/allantools/run.sh" speed > "$allan_out" 2> "$work/allan.log"; then
        awk '/^octave OADEV/ { b = "allan_octave" } /^all-tau OADEV/ { b = "allan_all" }
             b && ($1 == "allantools" || $1 == "reckon") && !seen[b $1]++ {
                 v = $2; if ($3 == "ms") v /= 1000
                 printf "result %s.%s %.6e s\n", ($1 == "reckon" ? "reckon" : "python"), b, v }' \
            "$allan_out" | record
    else
        cat "$work/allan.log" "$allan_out" >&2
        echo "compare.sh: bench/allantools/run.sh speed failed" >&2
    fi
fi

# The Kalman owner's own side-by-side (bench/filterpy/run compare: filterpy's median wall time
# against fusion-core's criterion benchmark of the same 3-state step), as a cross-check.
filterpy_line=""
if [ "$quick" -eq 0 ]; then
    step "cross-check: bash bench/filterpy/run compare (wall clock, criterion)"
    filterpy_line=$(FILTERPY_VENV=$venv bash "$here/filterpy/run" compare 2>/dev/null | tail -n1) \
        || filterpy_line="bench/filterpy/run compare failed"
fi

# Instructions inside step_<name> per call, for reckon's harness.
count_reckon() { # name steps
    local out=$work/callgrind.$1
    valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect="*step_$1*" \
        "$harness" count "$1" "$data" "$2" > "$work/$1.log" 2>&1 \
        || { cat "$work/$1.log" >&2; exit 1; }
    local total
    total=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$out")
    [ -n "$total" ] || total=$(sed -n 's/^totals: *\([0-9]*\).*/\1/p' "$out")
    echo "result count.reckon.$1 $(( total / $2 )) instructions" | record
}
# Instructions per step of a Python tool: the difference between a run of n2 and one of n1
# steps (same set-up), over n2 - n1.
count_python() { # task name n1 n2
    local t1 t2
    for n in "$3" "$4"; do
        valgrind --tool=callgrind --callgrind-out-file="$work/py.$2.$n" \
            "$py" "$here/compare.py" count "$1" "$data" "$n" > "$work/py.$2.$n.log" 2>&1 \
            || { cat "$work/py.$2.$n.log" >&2; exit 1; }
    done
    t1=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$work/py.$2.$3")
    t2=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$work/py.$2.$4")
    echo "result count.python.$2 $(( (t2 - t1) / ($4 - $3) )) instructions" | record
}

step "counting instructions (valgrind --tool=callgrind)"
for name in kf3_f64 kf3_f32 kf9_f64 kf9_f32 seed1d seed3d ahrs6 ahrs9; do
    count_reckon "$name" 5000
done
count_reckon zupt 5000
count_reckon estimator 5000
count_python kf3 kf3 500 1500
count_python kf9 kf9 500 1500
count_python ahrs6 ahrs6 1000 3000
count_python ahrs9 ahrs9 1000 3000

step "x-io Fusion C (gcc -O2) against reckon's AHRS: bash bench/fusion-c/run.sh"
fusion_out=$work/fusion-c.txt
bash "$here/fusion-c/run.sh" > "$fusion_out" 2> "$work/fusion-c.log" || {
    cat "$work/fusion-c.log" "$fusion_out" >&2
    echo "compare.sh: bench/fusion-c/run.sh failed (its own check: reckon's AHRS must not cost more)" >&2
}
awk '/^x-io Fusion/ { printf "result count.fusion_c.ahrs6 %s instructions\nresult count.fusion_c.ahrs9 %s instructions\n", $(NF-1), $NF }
     /^reckon fusion_core::ahrs/ { printf "result count.fusion_c_run.reckon_ahrs6 %s instructions\nresult count.fusion_c_run.reckon_ahrs9 %s instructions\n", $(NF-1), $NF }' \
    "$fusion_out" | record

echo
"$py" "$here/compare.py" report "$results" "$(uptime | sed 's/.*load average: //')" "$(nproc)"
if [ -s "$allan_out" ]; then
    echo
    echo "bash bench/allantools/run.sh speed (the Allan owner's comparison):"
    sed 's/^/    /' "$allan_out"
fi
if [ -n "$filterpy_line" ]; then
    echo
    echo "bench/filterpy/run compare (wall clock, median; the Kalman owner's check): $filterpy_line"
fi
