# Makefile: part of the gpcemu handoff, the target kit for the TMS320F28335 (${arithmetic}).
# make C2000_CGT=/path/to/ti-cgt-c2000_VERSION   ->  gpc_kit.out, to load with CCS or UniFlash
# The options that keep the step bit-exact with gpcemu's vectors:
#   -v28 -ml -mt                  the C28x, large memory model, unified memory
#   --float_support=fpu32         the F28335's single-precision FPU
#   --abi=coffabi                 TI's COFF ABI (double is 32 bits there; the step has none)
#   --fp_mode=strict              no relaxed floating point (the compiler's default, stated)
#   --fp_reassoc=off              no reassociation of floating-point operations
#   --float_operations_allowed=${float_ops}  what the step may do in floating point: refused otherwise
# -O2 optimises as the firmware would be built; the cycle counts are of this build.
ifndef C2000_CGT
$$(error set C2000_CGT to TI's C2000 code generation tools, e.g. make C2000_CGT=/opt/ti/ti-cgt-c2000_22.6.1.LTS)
endif
CL2000  := $$(C2000_CGT)/bin/cl2000
CFLAGS  := -v28 -ml -mt --float_support=fpu32 --abi=coffabi --fp_mode=strict \
           --fp_reassoc=off --float_operations_allowed=${float_ops} -O2 --c99 \
           --display_error_number -I. -I.. -I$$(C2000_CGT)/include
LDFLAGS := --stack_size=0x380 --heap_size=0x100 --rom_model --reread_libs \
           -i$$(C2000_CGT)/lib -l rts2800_fpu32.lib -m gpc_kit.map

gpc_kit.out: ../gpc_ctrl.c gpc_kit.c gpc_kit_vectors.c port_f28335.c F28335_RAM.cmd
	$$(CL2000) $$(CFLAGS) -c ../gpc_ctrl.c
	$$(CL2000) $$(CFLAGS) -c gpc_kit.c gpc_kit_vectors.c port_f28335.c
	$$(CL2000) $$(CFLAGS) -z $$(LDFLAGS) -o $$@ gpc_ctrl.obj gpc_kit.obj gpc_kit_vectors.obj \
	    port_f28335.obj F28335_RAM.cmd

# the report on CCS's console too (C I/O, after the timed calls): make clean printf
printf: CFLAGS += -DGPC_KIT_PRINTF
printf: gpc_kit.out

clean:
	rm -f *.obj gpc_kit.out gpc_kit.map

.PHONY: printf clean
