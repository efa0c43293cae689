# Builds the generated GPC step with your compiler and replays the emulator's vectors.
${make_note}CC ?= cc
CFLAGS ?= ${cflags}

.PHONY: test misra clean
test: gpc_test
	./gpc_test vectors.txt

gpc_test: gpc_ctrl.c gpc_arith.h gpc_ctrl.h gpc_params.h gpc_digest.h gpc_vectors.h gpc_test_driver.c
	$$(CC) $$(CFLAGS) -o gpc_test gpc_ctrl.c gpc_test_driver.c

clean:
	rm -f gpc_test

misra:
	cppcheck --addon=misra --std=c99 --quiet --error-exitcode=1 \
		--suppressions-list=misra_deviations.txt gpc_ctrl.c
	@echo "MISRA C:2012 (cppcheck): no finding beyond the deviations of misra_deviations.txt"
