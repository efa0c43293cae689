# gpcemu: `make run` (the main job) and `make test`; each sets up .venv when it is missing.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
GPCEMU  := $(BIN)/gpcemu
STAMP   := $(VENV)/.installed

.PHONY: help setup setup-tools bytecode run test test-fast lint targets bench golden clean

# The external toolchains the target and HDL tests run (Debian packages).
TOOLS_DEB := iverilog verilator yosys gcc-avr avr-libc simavr libsimavr-dev \
             gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm frama-c-base cppcheck

help:           ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/' | expand -t 16

$(STAMP): pyproject.toml constraints.txt
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[test,dev]'
	touch $(STAMP)

setup: $(STAMP) ## create .venv and install gpcemu (editable) with its test and lint tools

# The sources' bytecode, written before every command that runs them (up to date in about
# 0.1 s): where PYTHONDONTWRITEBYTECODE is set (CI's and this machine's environment) no
# import writes it, and every gpcemu process compiled its modules from source again
# (about 0.15 s of a `simulate`'s start-up). A stale file is ignored by Python itself.
bytecode: $(STAMP)
	@$(BIN)/python -m compileall -q host_tools emulator firmware tests/support scripts > /dev/null

setup-tools:    ## install the external toolchains with apt-get (root): AVR, ARM, QEMU, Frama-C, HDL
	apt-get update -qq
	DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(TOOLS_DEB)

run: $(STAMP) bytecode   ## the main job: the paper's experiments on the emulated hardware -> out/paper/report.md
	$(GPCEMU) paper --out out/paper

# make test: every test but those that time the machine's cores runs on two pytest-xdist
# workers, a file to a worker (a module's artefacts built once); then those that time the
# cores run alone (their timing is the machine's). --durations shows where the time went.
PARALLEL := -m 'not cores' -n 2 --dist loadfile --no-loadscope-reorder
ALONE    := -m cores
test: $(STAMP) bytecode  ## the whole test suite, slow tests included (two tiers; 9 to 16 minutes on 2 cores here, by the day's machine)
	@rc=0; $(BIN)/python -m pytest $(PARALLEL) --durations=15 || rc=$$?; \
	$(BIN)/python -m pytest $(ALONE) --durations=15 || rc=$$?; \
	exit $$rc

test-fast: $(STAMP) bytecode ## the unit tier: no slow test, no external toolchain, no process of its own
	$(BIN)/python -m pytest -m 'not slow and not toolchain and not processes' -n 2 --dist loadfile

lint: $(STAMP)  ## ruff (lint and format check) and pyright (standard), as .pre-commit-config.yaml runs them
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/pyright

targets: $(STAMP) bytecode ## the C handoff on an AVR (simavr) and a Cortex-M4 (QEMU), and Frama-C's proof
	$(BIN)/python -m gpcemu.targets.run $(TARGETS_ARGS)

# the last milestone's commit, which make bench times this checkout against (empty: not)
BENCH_AGAINST ?= 4c52adb
AGAINST_ARGS  ?=
bench: $(STAMP) bytecode ## benchmarks (they report, they do not pass or fail), then this checkout against the last milestone
	$(GPCEMU) bench $(BENCH_ARGS)
	@if [ -z "$(BENCH_AGAINST)" ]; then :; \
	elif git cat-file -e "$(BENCH_AGAINST)^{commit}" 2>/dev/null; then \
	  $(BIN)/python scripts/bench_against.py $(BENCH_AGAINST) . $(AGAINST_ARGS); \
	else echo "make bench: $(BENCH_AGAINST) is not in this clone's history: no side-by-side run"; fi

golden: $(STAMP) ## regenerate the golden regression vectors (deliberately: say why in the commit)
	PYTHONPATH=tests/support $(BIN)/python -m gpcemu_testing.make_golden

clean:          ## remove outputs and caches (keeps .venv)
	rm -rf out .pytest_cache .hypothesis
	find . -name __pycache__ -not -path './$(VENV)/*' -exec rm -rf {} +
