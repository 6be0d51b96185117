#!/usr/bin/env bash
# Footprint of the whole pipeline on a Cortex-M4F (thumbv7em-none-eabihf): the embedded/
# program (imu-driver FIFO capture + AHRS + 3-D dead reckoning on a sample loop).
#
#   bash bench/footprint.sh           # print the tables
#   bash bench/footprint.sh --check   # also exit 1 when a target is missed
#
# For opt-level "s" (embedded's release profile) and 3 (release-o3) it reports
#   - the sections (llvm-size -A): .vector_table, .text, .rodata (flash), .data (flash and
#     RAM), .bss (RAM);
#   - that no allocator is linked (no __rust_alloc / __rg_alloc / malloc / _sbrk symbol);
#   - the stack high-water mark, measured by painting the free RAM and running 40 s of samples
#     under qemu-system-arm -M mps2-an386 (the `qemu` feature; Debian: qemu-system-arm): the
#     deeper of the set-up (bring-up, constructors) and the sample loop, each shown;
# and checks the issue's targets at opt-level "s": flash < 64 KiB, RAM (.data + .bss + stack
# high-water, less the fake chip's register file, which stands in for the hardware) < 8 KiB.
# Needs the thumbv7em-none-eabihf rustup target and llvm-size/llvm-nm (or rust-size/rust-nm).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
check=0
[ "${1:-}" = "--check" ] && check=1
cd "$root/embedded"

size_tool=$(command -v llvm-size || command -v rust-size || true)
nm_tool=$(command -v llvm-nm || command -v rust-nm || true)
[ -n "$size_tool" ] && [ -n "$nm_tool" ] || {
    echo "footprint.sh: needs llvm-size and llvm-nm (Debian: llvm) or cargo-binutils" >&2
    exit 1
}
rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 || true

qemu=$(command -v qemu-system-arm || true)
if [ -z "$qemu" ] && [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
    echo "==> installing qemu-system-arm (Debian) for the stack measurement"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm) \
        >/dev/null 2>&1 || true
    qemu=$(command -v qemu-system-arm || true)
fi

# Where cargo puts the ELF: CARGO_TARGET_DIR if set (relative to embedded/, as cargo takes it).
bin_dir=${CARGO_TARGET_DIR:-target}/thumbv7em-none-eabihf
declare -A sec stack stack_setup stack_loop heap

section() { # elf name -> bytes
    "$size_tool" -A "$1" | awk -v s="$2" '$1 == s { print $2; found = 1 } END { if (!found) print 0 }'
}

failed=0
for opt in s 3; do
    if [ "$opt" = s ]; then profile=release qprofile=qemu; else profile=release-o3 qprofile=qemu-o3; fi
    echo "==> opt-level $opt: cargo build --profile $profile"
    cargo build --locked --quiet --profile "$profile"
    elf=$bin_dir/$profile/reckon-embedded
    for s in .vector_table .text .rodata .data .bss .uninit; do
        sec[$opt$s]=$(section "$elf" "$s")
    done

    # No heap: a no_std program that used alloc would need a #[global_allocator] and would
    # pull in these symbols.
    heap_syms=$("$nm_tool" -C "$elf" | grep -E '__rust_alloc|__rg_alloc|__rdl_alloc|__rust_realloc|alloc::alloc|\bmalloc\b|\b_sbrk\b|GlobalAlloc' || true)
    if [ -n "$heap_syms" ]; then
        echo "opt-level $opt: allocator symbols linked:" >&2
        echo "$heap_syms" >&2
        failed=1
        heap[$opt]=yes
    fi

    if [ -n "$qemu" ]; then
        echo "==> opt-level $opt: stack high-water under qemu-system-arm (cargo run --profile $qprofile --features qemu)"
        out=$(timeout 300 cargo run --locked --quiet --profile "$qprofile" --features qemu 2>&1) || {
            echo "$out" >&2
            echo "footprint.sh: the QEMU run failed" >&2
            exit 1
        }
        echo "$out" | sed 's/^/    /'
        stack[$opt]=$(echo "$out" | awk '$1 == "stack_high_water_bytes" { print $2 }')
        stack_setup[$opt]=$(echo "$out" | awk '$1 == "stack_setup_bytes" { print $2 }')
        stack_loop[$opt]=$(echo "$out" | awk '$1 == "stack_loop_bytes" { print $2 }')
        fake=$(echo "$out" | awk '$1 == "size_of_fake_chip_bytes" { print $2 }')
    else
        echo "==> no qemu-system-arm: stack high-water not measured (apt-get install qemu-system-arm)"
    fi
done

kib() { awk -v b="$1" 'BEGIN { printf "%.1f KiB", b / 1024 }'; }

echo
echo "Cortex-M4F (thumbv7em-none-eabihf), embedded/: imu-driver FIFO + AHRS (9-axis) + 3-D dead reckoning"
printf '%-22s %12s %12s\n' "bytes" 'opt-level "s"' "opt-level 3"
for s in .vector_table .text .rodata .data .bss; do
    printf '%-22s %12s %12s\n' "$s" "${sec[s$s]}" "${sec[3$s]}"
done
declare -A flash ram
for opt in s 3; do
    flash[$opt]=$(( sec[$opt.vector_table] + sec[$opt.text] + sec[$opt.rodata] + sec[$opt.data] ))
    ram[$opt]=""
    if [ -n "${stack[$opt]:-}" ]; then
        ram[$opt]=$(( sec[$opt.data] + sec[$opt.bss] + sec[$opt.uninit] + stack[$opt] - fake ))
    fi
done
printf '%-22s %12s %12s\n' "flash (all above)" "${flash[s]}" "${flash[3]}"
printf '%-22s %12s %12s\n' "  stack, set-up" "${stack_setup[s]:-n/a}" "${stack_setup[3]:-n/a}"
printf '%-22s %12s %12s\n' "  stack, sample loop" "${stack_loop[s]:-n/a}" "${stack_loop[3]:-n/a}"
printf '%-22s %12s %12s\n' "stack high-water" "${stack[s]:-n/a}" "${stack[3]:-n/a}"
printf '%-22s %12s %12s\n' "RAM (less fake chip)" "${ram[s]:-n/a}" "${ram[3]:-n/a}"
printf '%-22s %12s %12s\n' "heap" "${heap[s]:-none}" "${heap[3]:-none}"

echo
limit_flash=$(( 64 * 1024 )) limit_ram=$(( 8 * 1024 ))
if [ "${flash[s]}" -lt "$limit_flash" ]; then
    echo "flash at opt-level s: $(kib "${flash[s]}") < 64 KiB: met"
else
    echo "flash at opt-level s: $(kib "${flash[s]}") >= 64 KiB: MISSED"
    failed=1
fi
if [ -z "${ram[s]}" ]; then
    echo "RAM at opt-level s: not measured (no qemu-system-arm)"
elif [ "${ram[s]}" -lt "$limit_ram" ]; then
    echo "RAM at opt-level s: $(kib "${ram[s]}") < 8 KiB: met"
else
    echo "RAM at opt-level s: $(kib "${ram[s]}") >= 8 KiB: MISSED"
    failed=1
fi
if [ "$check" -eq 1 ] && [ "$failed" -ne 0 ]; then
    exit 1
fi
