#!/usr/bin/env bash
# CPU cost of `reckon run` at 1125 Hz on this host, on the simulated ICM-20948.
#
#   bash bench/run_cpu.sh [ODR_HZ]      # default 1125
#
# 1. Real-time runs (`--pace realtime`, binary frames to /dev/null) of 2 s and 32 s under
#    /usr/bin/time: their difference in user + system CPU time over 30 s is what the loop
#    costs per second of running, without the start-up (the simulator's set-up is most of it).
#    That includes the simulated chip itself, which real hardware does not cost.
# 2. One run as fast as it goes under valgrind --tool=callgrind: the instructions of the
#    loop, of the simulator's bus transactions inside it, of the fusion (AHRS + dead
#    reckoning) and of the stream encoding, per sample. The loop's share outside the
#    simulator scales the CPU time of step 1 to what `reckon run` costs on its own.
# Needs cargo, valgrind (callgrind_annotate) and /usr/bin/time.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
odr=${1:-1125}
for tool in cargo valgrind callgrind_annotate /usr/bin/time; do
    command -v "$tool" >/dev/null || { echo "run_cpu.sh: needs $tool" >&2; exit 1; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[ -n "${RECKON_KEEP:-}" ] && trap - EXIT && echo "keeping $work" >&2

echo "==> cargo build --release --bin reckon" >&2
(cd "$root" && cargo build --quiet --release --bin reckon)
reckon=$root/target/release/reckon

cpu_s() { # seconds -> user+sys CPU seconds of a real-time run
    /usr/bin/time -f '%U %S' -o "$work/time" "$reckon" run --sim rounds --odr "$odr" \
        --duration "$1s" --pace realtime --format binary > /dev/null 2> "$work/run.err" \
        || { cat "$work/run.err" >&2; exit 1; }
    awk '{ print $1 + $2 }' "$work/time"
}
echo "==> real-time runs of 2 s and 32 s at $odr Hz ($(uptime | sed 's/.*load average/load average/'))" >&2
short=$(cpu_s 2)
long=$(cpu_s 32)
tail -n1 "$work/run.err" >&2

echo "==> callgrind over 10 s of samples (--pace fast)" >&2
valgrind --tool=callgrind --callgrind-out-file="$work/cg" "$reckon" run --sim rounds --odr "$odr" \
    --duration 10s --pace fast --format binary > /dev/null 2> "$work/cg.err" \
    || { cat "$work/cg.err" >&2; exit 1; }
samples=$(grep -o '[0-9]* samples over' "$work/cg.err" | awk '{ print $1 }')
# (From another directory: inside the repository callgrind_annotate resolves the source paths
# and lists the functions differently.)
(cd "$work" && callgrind_annotate --inclusive=yes --auto=no --threshold=100 cg > cg.txt 2>/dev/null)
inclusive() { # function -> its inclusive instructions (the largest of its entries: callgrind
    # also lists the pieces inlined from other source files under the same name)
    local v
    v=$(grep -F -- "$1 [" "$work/cg.txt" | awk '{ gsub(",", "", $1); if ($1 + 0 > m) m = $1 + 0 } END { if (m) print m }')
    [ -n "$v" ] || { echo "run_cpu.sh: no '$1' in the callgrind profile" >&2; exit 1; }
    echo "$v"
}
loop=$(inclusive 'pipeline/mod.rs:reckon::pipeline::drive')
sim=$(inclusive 'SharedHat as embedded_hal::i2c::I2c>::transaction')
fusion=$(inclusive 'reckon::pipeline::fusion::Fusion::update')
# The writer may be inlined into the loop; its encoding is then the stream's cost.
if grep -qF -- 'reckon::stream::EstimateWriter<W>::write [' "$work/cg.txt"; then
    stream=$(inclusive 'reckon::stream::EstimateWriter<W>::write')
else
    stream=$(inclusive 'reckon::stream::binary::encode')
fi

awk -v short="$short" -v long="$long" -v loop="$loop" -v sim="$sim" -v fusion="$fusion" \
    -v stream="$stream" -v n="$samples" -v odr="$odr" 'BEGIN {
    per_s = (long - short) / 30.0
    own = (loop - sim) / loop
    printf "\nreckon run --sim rounds --odr %s --pace realtime --format binary (%d samples in 10 s)\n", odr, n
    printf "  CPU per second of running, simulator included: %.1f ms/s (%.2f %% of one core)\n", per_s * 1e3, per_s * 100
    printf "  instructions per sample: loop %.0f = simulated chip %.0f + reckon %.0f\n", loop / n, sim / n, (loop - sim) / n
    printf "    of which fusion (AHRS + dead reckoning) %.0f, stream encoding %.0f, driver and the rest %.0f\n", fusion / n, stream / n, (loop - sim - fusion - stream) / n
    printf "  reckon alone (the loop less the simulator, by instructions): %.1f ms/s (%.2f %% of one core)\n", per_s * own * 1e3, per_s * own * 100
}'
