"""Build the PWM block with Icarus Verilog and co-simulate it against the gpcemu
emulator (``make test``); prints the edges compared and the mismatches."""

import sys

from gpcemu.fpga.cosim import run

if __name__ == "__main__":
    res = run(".", dump="--dump" in sys.argv)
    print(
        f"co-simulation: {res['periods']} carrier periods, {res['writes']} code writes, "
        f"{res['resets']} resets: {res['gate_edges']} gate edges and "
        f"{res['compare_loads']} compare loads compared, {res['mismatches']} mismatches"
    )
    sys.exit(0 if res["mismatches"] == 0 else 1)
