/* F28335_RAM.cmd: part of the gpcemu handoff, the target kit's linker command file for
 * the TMS320F28335 (TI's COFF ABI, --abi=coffabi), loaded by a debugger. The code, the
 * step's parameters (.econst), its state and the stack are in zero-wait SARAM, as the
 * firmware would run them; the vectors (gpc_kit_vectors: 8 words each, about 75k words
 * for 9,300 vectors) go to flash, which the loader programs. They are read outside the
 * timed spans, so the flash's wait states do not enter the cycle counts. */
MEMORY
{
PAGE 0 :   /* program */
   BEGIN    : origin = 0x000000, length = 0x000002   /* M0: the debugger's entry branch */
   RAML0L3  : origin = 0x008000, length = 0x004000   /* L0-L3 SARAM */
   FLASH    : origin = 0x300000, length = 0x03FF80   /* sectors H..A */
   RESET    : origin = 0x3FFFC0, length = 0x000002
PAGE 1 :   /* data */
   RAMM1    : origin = 0x000400, length = 0x000400   /* M1 SARAM: the stack */
   RAML4L7  : origin = 0x00C000, length = 0x004000   /* L4-L7 SARAM */
}

SECTIONS
{
   .text           : > RAML0L3, PAGE = 0
   .cinit          : > RAML0L3, PAGE = 0
   .pinit          : > RAML0L3, PAGE = 0
   .switch         : > RAML0L3, PAGE = 0
   .reset          : > RESET,   PAGE = 0, TYPE = DSECT
   gpc_kit_vectors : > FLASH,   PAGE = 0
   .stack          : > RAMM1,   PAGE = 1
   .econst         : > RAML4L7, PAGE = 1
   .ebss           : > RAML4L7, PAGE = 1
   .esysmem        : > RAML4L7, PAGE = 1
   .cio            : > RAML4L7, PAGE = 1
}
