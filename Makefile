# shearjam — build, demo, tests, benchmarks, figures.
# `make demo` and `make test` install the missing Debian packages first (tools/deps.sh).
CC      ?= gcc
PY      := /usr/bin/python3
# `make TIMERS=1 ...` builds into build-timers/ with the named timers of harness/timer.h on
# (bench_step prints them); the default build compiles them out.
TIMERS  ?= 0
BUILD   := $(if $(filter 1,$(TIMERS)),build-timers,build)
OPT     ?= -O3
CFLAGS  ?= $(OPT) -g
CFLAGS  += -std=c11 -D_DEFAULT_SOURCE -Wall -Wextra -Wno-unused-parameter -fopenmp -MMD -MP \
           -I. -I/usr/include/suitesparse $(shell pkg-config --cflags hdf5 2>/dev/null)
ifeq ($(TIMERS),1)
CFLAGS  += -DSJ_TIMERS
endif
# `make test SAN=1` (or any target) builds everything, the binary the tests run included, with
# AddressSanitizer + UndefinedBehaviorSanitizer into build/; the next plain `make` rebuilds
# without them (the flags stamp below). Run-time options: tools/san.env.
SAN     ?= 0
ifeq ($(SAN),1)
OPT     := -O1
CFLAGS  += -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
LDSAN   := -fsanitize=address,undefined
endif
# ISA flags go on the SIMD kernel files only: the binary stays portable, dispatch picks at run time.
SIMD_FLAGS := -mavx2 -mfma
LDLIBS  := $(shell pkg-config --libs hdf5 2>/dev/null) -lcholmod -linih -lopenblas -lm -fopenmp $(LDSAN)
GIT_HASH := $(shell git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)$(shell git diff --quiet 2>/dev/null || echo -dirty)
PROV    := -DSJ_GIT_HASH='"$(GIT_HASH)"' -DSJ_CFLAGS='"$(strip $(OPT) -fopenmp)"'

LIB_SRC   := $(filter-out sim/main.c,$(wildcard core/*.c kernels/*.c solver/*.c sim/*.c continuum/*.c io/*.c harness/*.c))
LIB_OBJ   := $(LIB_SRC:%.c=$(BUILD)/%.o)
TEST_SRC  := $(wildcard tests/test_*.c)
TEST_BIN  := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
BENCH_SRC := $(wildcard bench/*.c)
BENCH_BIN := $(BENCH_SRC:bench/%.c=$(BUILD)/bench/%)
LIB       := $(BUILD)/libshearjam.a
BIN       := $(BUILD)/shearjam

# Objects depend on the compile flags: a change of flags (SAN, OPT, CFLAGS) rebuilds everything.
FLAGS_STAMP := $(BUILD)/.flags
$(shell mkdir -p $(BUILD); echo '$(CFLAGS) $(LDLIBS)' | cmp -s - $(FLAGS_STAMP) || echo '$(CFLAGS) $(LDLIBS)' > $(FLAGS_STAMP))

.PHONY: all deps demo test bench bench-quick figures fuzz steady-sweep readme clean check-interop \
        check-slurm
all: $(BIN) $(TEST_BIN) $(BENCH_BIN)

deps:
	@sh tools/deps.sh

$(LIB_OBJ) $(BUILD)/sim/main.o $(TEST_BIN) $(BENCH_BIN): $(FLAGS_STAMP)

# The provenance object carries the git hash: rebuilt whenever the hash (or -dirty) changes, so
# a binary never reports the commit of an older build.
GIT_STAMP := $(BUILD)/.git_hash
$(shell mkdir -p $(BUILD); echo '$(GIT_HASH)' | cmp -s - $(GIT_STAMP) || echo '$(GIT_HASH)' > $(GIT_STAMP))

$(BUILD)/%_avx2.o: %_avx2.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(SIMD_FLAGS) -c $< -o $@
$(BUILD)/io/provenance.o: io/provenance.c $(GIT_STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PROV) -c $< -o $@
$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^
$(BIN): $(BUILD)/sim/main.o $(LIB)
	$(CC) $(CFLAGS) $^ $(LDLIBS) -o $@
$(BUILD)/tests/%: tests/%.c $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $< $(LIB) $(LDLIBS) -lcmocka -o $@
$(BUILD)/bench/%: bench/%.c $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $< $(LIB) $(LDLIBS) -o $@

# provenance.o must be rebuilt when the commit changes
$(BUILD)/io/provenance.o: $(wildcard .git/HEAD .git/index)

demo: deps
	@$(MAKE) --no-print-directory $(BIN)
	@mkdir -p out
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 ./$(BIN) run configs/demo.ini --set output=out/demo.h5
	$(PY) tools/plot_run.py out/demo.h5 out/demo

test: deps
	@$(MAKE) --no-print-directory $(BIN) $(TEST_BIN)
	@$(if $(filter 1,$(SAN)),. tools/san.env &&) OPENBLAS_NUM_THREADS=1 sh tools/run_tests.sh $(TEST_BIN)

bench: deps
	@$(MAKE) --no-print-directory $(BIN) $(BENCH_BIN)
	@sh tools/run_bench.sh full

bench-quick: deps
	@$(MAKE) --no-print-directory $(BIN) $(BENCH_BIN)
	@sh tools/run_bench.sh quick

figures:
	@sh tools/deps.sh figures
	@$(MAKE) --no-print-directory $(BIN)
	@sh tools/figures.sh

# steady walls flow rules in the paper's units: 16 (J, P_hat) points, A of f = exp(-A/P_hat)
steady-sweep: deps
	@$(MAKE) --no-print-directory $(BIN)
	@sh tools/steady_sweep.sh

# Fuzzing (README "Fuzzing"): `make fuzz` builds the libFuzzer harnesses of fuzz/ with clang
# (coverage + ASan + UBSan on the whole library) into build-fuzz/; `make fuzz FUZZ_SECONDS=1800`
# also runs each for that long on a copy of its corpus (tools/fuzz.sh). `make test` replays the
# stored corpus (tests/test_fuzz_corpus.c). With -fopenmp=libgomp clang compiles the OpenMP
# pragmas out: the harnesses run serially, which is what a fuzzer wants.
FZ        := build-fuzz
FZ_CFLAGS := -g -O1 -std=c11 -D_DEFAULT_SOURCE -Wall -Wno-unused-parameter -MMD -MP -I. -I/usr/include/suitesparse \
             $(shell pkg-config --cflags hdf5 2>/dev/null) -fopenmp=libgomp \
             -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer \
             -Wno-unused-function
FZ_LIBS   := $(shell pkg-config --libs hdf5 2>/dev/null) -lcholmod -linih -lopenblas -lm -lgomp
FZ_OBJ    := $(LIB_SRC:%.c=$(FZ)/%.o)
FZ_BIN    := $(FZ)/fuzz_ini $(FZ)/fuzz_init $(FZ)/fuzz_restart
FUZZ_SECONDS ?= 0
$(FZ)/%_avx2.o: %_avx2.c
	@mkdir -p $(dir $@)
	clang $(FZ_CFLAGS) -fsanitize=fuzzer-no-link $(SIMD_FLAGS) -c $< -o $@
$(FZ)/io/provenance.o: io/provenance.c
	@mkdir -p $(dir $@)
	clang $(FZ_CFLAGS) -fsanitize=fuzzer-no-link $(PROV) -c $< -o $@
$(FZ)/%.o: %.c
	@mkdir -p $(dir $@)
	clang $(FZ_CFLAGS) -fsanitize=fuzzer-no-link -c $< -o $@
$(FZ)/libshearjam.a: $(FZ_OBJ)
	@rm -f $@
	ar rcs $@ $^
$(FZ)/fuzz_%: fuzz/fuzz_%.c fuzz/fuzz_common.h $(FZ)/libshearjam.a
	clang $(FZ_CFLAGS) -DSJ_LIBFUZZER -fsanitize=fuzzer $< $(FZ)/libshearjam.a $(FZ_LIBS) -o $@
fuzz:
	@sh tools/deps.sh fuzz
	@$(MAKE) --no-print-directory $(FZ_BIN)
	@if [ "$(FUZZ_SECONDS)" -gt 0 ]; then sh tools/fuzz.sh $(FUZZ_SECONDS); fi

# ParaView reads the XDMF sidecar for real (README "Output layout"): a fresh demo-sized run, its
# XDMF opened with pvpython under xvfb-run, time steps and point arrays checked against the
# HDF5, one frame rendered to out/interop_paraview.png. Not in `make test` (the package is large).
check-interop:
	@sh tools/deps.sh
	@sh tools/deps.sh interop
	@$(MAKE) --no-print-directory $(BIN)
	@mkdir -p out
	OMP_NUM_THREADS=1 ./$(BIN) run configs/demo.ini --set output=out/interop.h5 \
	    --set strain_end=0.2 --set progress=0 > /dev/null
	xvfb-run -a pvpython --force-offscreen-rendering tools/check_paraview.py out/interop.xdmf \
	    out/interop.h5 out/interop_paraview.png

# The job-array path of tools/jobs.sh on a real single-node Slurm started here from Debian's
# slurm-wlm + munge (tools/check_slurm.sh: two small runs submitted with sbatch and verified).
check-slurm:
	@sh tools/deps.sh
	@sh tools/deps.sh slurm
	@$(MAKE) --no-print-directory $(BIN)
	sh tools/check_slurm.sh

readme: $(BIN)
	sh tools/readme_params.sh $(BIN)

clean:
	rm -rf $(BUILD) build-fuzz

-include $(LIB_OBJ:.o=.d) $(BUILD)/sim/main.d $(wildcard $(FZ_OBJ:.o=.d) $(FZ_BIN:=.d))
