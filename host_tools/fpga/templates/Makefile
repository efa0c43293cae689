# The PWM block: self-checking vectors, co-simulation, lint, synthesis.
# test-vectors needs only iverilog and verilator; test and waves need a Python with
# gpcemu and cocotb (make PYTHON=/path/to/python test).
PYTHON ?= python3
SOURCES = tb_vectors.v gpc_pwm.v

.PHONY: test test-vectors test-icarus test-verilator waves lint synth clean
test-vectors: test-icarus test-verilator

test-icarus:
	iverilog -g2005 -I. -o tb_vectors.vvp -s tb_vectors $(SOURCES)
	vvp -n tb_vectors.vvp

test-verilator:
	verilator --binary --timing -Wno-fatal -Wno-lint -Wno-style -I. --top-module tb_vectors \
		-Mdir obj_dir -o tb_vectors $(SOURCES)
	./obj_dir/tb_vectors

test:
	$(PYTHON) run_cosim.py

waves:
	$(PYTHON) run_cosim.py --dump

lint:
	verilator --lint-only -Wall -I. gpc_pwm.v

synth:
	yosys -q -p "read_verilog -I. gpc_pwm.v; synth_ice40 -top gpc_pwm; stat"

clean:
	rm -rf sim_build results.xml cosim_result.json rtl.vcd tb_vectors.vvp obj_dir
