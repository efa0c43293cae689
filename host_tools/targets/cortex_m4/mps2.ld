/* mps2.ld: one 4 MiB SRAM at 0 (MPS2-AN386 ZBT SSRAM1) for code, data, heap and stack. */
ENTRY(Reset_Handler)
MEMORY { RAM (rwx) : ORIGIN = 0x00000000, LENGTH = 4M }
SECTIONS
{
    .text : { KEEP(*(.isr_vector)) *(.text*) *(.rodata*) . = ALIGN(4); } > RAM
    .ARM.exidx : { *(.ARM.exidx*) } > RAM
    .init_array : { __init_array_start = .; KEEP(*(.init_array*)) __init_array_end = .; } > RAM
    .data : { *(.data*) . = ALIGN(4); } > RAM
    .bss (NOLOAD) : { __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(4); __bss_end__ = .; } > RAM
    end = .;
    __end__ = .;
    __stack_top__ = ORIGIN(RAM) + LENGTH(RAM);
    __StackTop = __stack_top__;
}
