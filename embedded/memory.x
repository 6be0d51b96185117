/* A generic Cortex-M4F part (e.g. STM32F411: 512 KiB flash, 128 KiB RAM). The pipeline's
   budget is far smaller (64 KiB flash, 8 KiB RAM at opt-level "s"); see the README. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
