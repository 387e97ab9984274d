/* Minimal linker script for QEMU's mps2-an386 (Cortex-M4F): code in ZBT SSRAM1 at
 * 0x00000000 (4 MiB), data and stack in ZBT SSRAM2/3 at 0x20000000 (4 MiB). */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(wmr_reset)
STACK_SIZE = 0x4000;

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > CODE
  .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > CODE
  .ARM.exidx : { *(.ARM.exidx*) } > CODE
  __data_load = LOADADDR(.data);
  .data : { __data_start = .; *(.data*) . = ALIGN(4); __data_end = .; } > RAM AT > CODE
  .bss (NOLOAD) : { __bss_start = .; *(.bss*) *(COMMON) . = ALIGN(4); __bss_end = .; } > RAM
  .stack (NOLOAD) : { . = ALIGN(8); __stack_limit = .; . += STACK_SIZE; __stack_top = .; } > RAM
  end = .;
  _end = .;
}
