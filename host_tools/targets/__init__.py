"""The C handoff run where it will run: an AVR in simavr and a Cortex-M4 / M4F in QEMU
(:mod:`gpcemu.targets.run`, ``make targets``), and the static proof of the step
(Frama-C EVA, :mod:`gpcemu.targets.prove`). Each folder beside the modules holds one
target's own harness sources."""
