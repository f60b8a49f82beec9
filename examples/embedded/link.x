/* Minimal memory map of a Cortex-M4F part (1 MiB flash, 128 KiB RAM); no runtime crate. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
ENTRY(reset);
SECTIONS
{
  .vector_table ORIGIN(FLASH) : { LONG(ORIGIN(RAM) + LENGTH(RAM)); LONG(reset | 1); } > FLASH
  .text : { *(.text .text.*); } > FLASH
  .rodata : { *(.rodata .rodata.*); } > FLASH
  .data : { *(.data .data.*); } > RAM AT > FLASH
  .bss (NOLOAD) : { *(.bss .bss.*); } > RAM
  /DISCARD/ : { *(.ARM.exidx .ARM.exidx.*); }
}
