/* The memory of QEMU's mps2-an386 board (a Cortex-M4F: code at 0x0, SRAM at 0x2000_0000), so
   the same image runs under `qemu-system-arm -M mps2-an386` for the stack measurement. The
   sizes are a small STM32F4's (e.g. STM32F411: 512 KiB flash, 128 KiB RAM); the pipeline's
   budget is far smaller (64 KiB flash, 8 KiB RAM at opt-level "s"), checked by
   bench/footprint.sh; see the README. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
