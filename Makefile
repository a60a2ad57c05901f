# activeshell: plain Makefile. `make` builds ./activeshell; `make test` runs
# the test suite; `make run` runs model 1 at a default pressure.
CC      ?= cc
BUILD   := build
PKGS    := lua5.4 libedit lapack
# LAPACK (stability spectra, src/run/stability.c): also linked into the C tests and fuzzers
# (read when first used, like PKG_CFLAGS below: deps may install pkg-config)
LAPACK_LIBS = $(eval LAPACK_LIBS := $(shell pkg-config --libs lapack 2>/dev/null || echo -llapack))$(LAPACK_LIBS)
# Threads for large networks (s.threads); `make OPENMP=` builds without.
OPENMP  ?= -fopenmp
WARN    := -Wall -Wextra -Wshadow -Wno-unused-parameter -Wstrict-prototypes $(if $(OPENMP),,-Wno-unknown-pragmas)
# One portable build: baseline x86-64, with the force and curvature kernels
# also built for AVX2/FMA and AVX-512 and chosen at run time (src/core/kernels.c;
# AS_KERNELS=avx512|avx2|baseline forces one). IEEE semantics are kept: no
# -ffast-math, only errno is not set, and no FMA contraction (-ffp-contract=off
# below: GCC's -std=c11 implies it, clang's default contracts, and the levels'
# bits would differ). MARCH=-march=native tunes the rest too.
MARCH   ?=
OPT     ?= -O3 $(MARCH) -fno-math-errno
CFLAGS  ?= $(OPT) -g
# pkg-config runs once, when a recipe first needs it: every compile waits for
# deps (the build folder's order-only prerequisite), so on a fresh machine it
# reads the packages that deps has just installed, with -j too.
PKG_CFLAGS = $(eval PKG_CFLAGS := $(shell pkg-config --cflags $(PKGS) 2>/dev/null))$(PKG_CFLAGS)
PKG_LIBS   = $(eval PKG_LIBS := $(shell pkg-config --libs $(PKGS) 2>/dev/null))$(PKG_LIBS)
BASE_CFLAGS = -std=c11 -ffp-contract=off -D_GNU_SOURCE $(WARN) -Iinclude $(CFLAGS) $(OPENMP)
ALL_CFLAGS = $(BASE_CFLAGS) $(PKG_CFLAGS)
LIBS    = $(PKG_LIBS) -lm

# The core library is every src/*.c but the program's own files (the Lua
# binding lua_*.c, the REPL and main), so a new concern is a new file.
# The source tree is in layers, each using only those before it:
# core (the network, forces, curvature, observables), numerics (the
# integrators), run (callbacks, the run loop), io (checkpoints, VTK, NPZ);
# the library is those four. lua (the binding) and app (the program) make
# ./activeshell. A new concern is a new file in its layer.
LAYERS   := core numerics run io
CORE_SRC := $(foreach d,$(LAYERS),$(wildcard src/$(d)/*.c))
APP_SRC  := $(wildcard src/lua/*.c) $(wildcard src/app/*.c)
vpath %.c $(addprefix src/,$(LAYERS)) src/lua src/app
# private headers: the core's structs (src/core/internal.h), the binding's
# entry points (src/lua/lua_shell.h), the program's (src/app/app.h)
PRIV_INC := -Isrc/core -Isrc/lua -Isrc/app
C_TESTS  := $(patsubst tests/%.c,$(BUILD)/%,$(wildcard tests/test_*.c))
CORE_OBJ := $(patsubst %.c,$(BUILD)/%.o,$(notdir $(CORE_SRC)))
# the kernel levels (x86-64 only): forces.c, curvature.c and sweep.c once more per level
KERNEL_SRC := forces.c curvature.c sweep.c
ifneq ($(findstring x86_64,$(shell $(CC) -dumpmachine)),)
BASE_CFLAGS += -DAS_DISPATCH
CORE_OBJ += $(KERNEL_SRC:%.c=$(BUILD)/%-v3.o) $(KERNEL_SRC:%.c=$(BUILD)/%-v4.o)
endif
$(BUILD)/%-v3.o: %.c $(BUILD)/flags | $(BUILD)
	$(CC) $(ALL_CFLAGS) $(PRIV_INC) -march=x86-64-v3 -DAS_LEVEL=3 -MMD -MP -c $< -o $@
$(BUILD)/%-v4.o: %.c $(BUILD)/flags | $(BUILD)
	$(CC) $(ALL_CFLAGS) $(PRIV_INC) -march=x86-64-v4 -DAS_LEVEL=4 -MMD -MP -c $< -o $@
APP_OBJ  := $(patsubst %.c,$(BUILD)/%.o,$(notdir $(APP_SRC)))

.PHONY: all deps run test check clean bench answer stress
all: deps activeshell

# System packages: installed with apt-get when missing and we are root,
# otherwise named exactly.
DEB_PKGS := liblua5.4-dev libedit-dev pkg-config gnuplot-nox tmux parallel bc python3-numpy liblapack-dev
DEPS_SH ?= ./tools/deps.sh
deps:
	@$(DEPS_SH) $(DEB_PKGS)

# header dependencies are generated (-MMD -MP), never listed by hand
$(BUILD)/%.o: %.c $(BUILD)/flags | $(BUILD)
	$(CC) $(ALL_CFLAGS) $(PRIV_INC) -MMD -MP -c $< -o $@
# the program sees the core through its public header only
$(patsubst %.c,$(BUILD)/%.o,$(notdir $(wildcard src/app/*.c))): PRIV_INC := -Isrc/lua -Isrc/app
-include $(wildcard $(BUILD)/*.d)
$(BUILD): | deps
	mkdir -p $(BUILD)
# The compiler and its flags of the last build: rewritten only when they
# change (make CFLAGS=..., OPENMP=, MARCH=, CC=), so that every object is
# then built again instead of mixing flags (an object without OpenMP in a
# program with it). Compared when the Makefile is read, so that an
# unchanged build has nothing to remake (make -n lists only the package
# check, deps, which runs on every build); the
# packages' flags are left out, as pkg-config may not be installed yet.
FLAGS_NOW := $(strip $(CC) $(BASE_CFLAGS))
FLAGS_WAS := $(strip $(file <$(BUILD)/flags))
.PHONY: FORCE
$(BUILD)/flags: $(if $(subst x$(FLAGS_WAS)x,,x$(FLAGS_NOW)x),FORCE) | $(BUILD)
	$(file >$@,$(FLAGS_NOW))

$(BUILD)/libactiveshell.a: $(CORE_OBJ)
	ar rcs $@ $^

activeshell: $(APP_OBJ) $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) -o $@ $(APP_OBJ) $(BUILD)/libactiveshell.a $(LIBS)

$(BUILD)/test_%: tests/test_%.c $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) $(PRIV_INC) -MMD -MP -o $@ $< $(BUILD)/libactiveshell.a $(LAPACK_LIBS) -lm

run: all
	./activeshell scripts/model1.lua p=0.05

# what only some tests use (their tests say SKIP without it): the readers that
# the output tests check files against (pandas, VTK's own, xmllint), and clang,
# whose kernels must contract no FMA either
TEST_PKGS := python3-pandas python3-vtk9 libxml2-utils clang
test: all $(C_TESTS)
	@$(DEPS_SH) --optional $(TEST_PKGS)
	@./tests/run.sh

# The fast tier: unit tests of the core (C) and of the binding (Lua API,
# hostile callbacks, checkpoints, continuation), seconds rather than minutes.
check: all $(C_TESTS)
	@./tests/run.sh --fast

# The randomized signal stress (tests/stress_signals.sh): STRESS_N signals
# (SIGINT, SIGTERM, a second SIGINT, SIGKILL, a SIGKILL during the
# resume=) at random moments of short model runs, each checked and
# resumed; the seed is printed (STRESS_SEED= replays it). Not part of
# make test, which runs a tiny fixed-seed version (test_stress_signals.sh).
STRESS_N ?= 40
STRESS_SEED ?=
stress: all
	@sh tests/stress_signals.sh $(STRESS_N) $(STRESS_SEED)

# Benchmarks: ratios measured side by side in one process (never a timed test).
$(BUILD)/bench_step: bench/bench_step.c bench/floor.c bench/floor.h $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) $(PRIV_INC) -o $@ bench/bench_step.c bench/floor.c $(BUILD)/libactiveshell.a -lm
$(BUILD)/bench_axial: bench/bench_axial.c $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) $(PRIV_INC) -o $@ $< $(BUILD)/libactiveshell.a $(LAPACK_LIBS) -lm
bench: all $(BUILD)/bench_step $(BUILD)/bench_axial
	./$(BUILD)/bench_step
	./$(BUILD)/bench_axial
	./activeshell bench/symmetric_path.lua
	./activeshell bench/watch_bound.lua
	./activeshell bench/lua_overhead.lua
	./activeshell bench/fire_ratio.lua
	./activeshell bench/stable_dt.lua
	./bench/sweep_speedup.sh

# The peer side by side (not part of make test): LAMMPS from Debian, found
# or installed, against activeshell on the same swollen network (bench/bench_peer.c).
$(BUILD)/bench_peer: bench/bench_peer.c $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) $(PRIV_INC) -o $@ $< $(BUILD)/libactiveshell.a -lm
.PHONY: bench-peer
bench-peer: all $(BUILD)/bench_peer
	@command -v lmp >/dev/null || ./tools/deps.sh lammps
	./$(BUILD)/bench_peer

# Charts of the numerics (scripts/chart_*.lua; chart_lib.lua is their
# helper): PNG, SVG and CSV in figures/numerics/. Minutes, not a test.
CHARTS := $(filter-out scripts/chart_lib.lua,$(wildcard scripts/chart_*.lua))
.PHONY: chart
chart: all
	@for c in $(CHARTS); do echo "./activeshell $$c"; ./activeshell $$c || exit 1; done

# The reproduction of the paper (scripts/figures/): every figure, movie,
# critical pressure and the claims table into figures/ (README.md), in
# 5 to 14 minutes on 2 cores (PNG, GIF, CSV; the PNGs and GIFs are committed); it also writes tests/reference/figures.csv, which
# figures-quick (about a minute, at dt = 1e-2) checks.
.PHONY: figures figures-quick
figures: all
	@t0=$$(date +%s); ./activeshell -q scripts/figures/all.lua && echo "make figures: $$(( $$(date +%s) - t0 )) s"
figures-quick: all
	./activeshell -q scripts/figures/quick.lua

# Time to an answer (issue 6): whole curves and located transitions.
answer: all
	./activeshell scripts/time_to_answer.lua model=model1 p_lo=0.05 p_hi=0.09 step=0.001 symmetry=axial
	./activeshell scripts/time_to_answer.lua model=model2 p_lo=0.05 p_hi=0.09 step=0.001 symmetry=axial
	./activeshell scripts/time_to_answer.lua model=model3 p_lo=0.02 p_hi=0.4 step=0.01 symmetry=axial

# every build tree and program the targets make (check-sanitize's,
# check-valgrind's, the fuzzers'); `make clean all` (also with -j) cleans
# before it builds: the goals then run one after the other
clean:
	rm -rf $(BUILD) build build-san build-vg build-fuzz activeshell activeshell-san activeshell-vg
ifneq ($(filter clean,$(MAKECMDGOALS)),)
.NOTPARALLEL:
endif

# Install: `make install PREFIX=... [DESTDIR=...]`; `make uninstall`. The
# program finds its Lua library in ../share/activeshell/lua beside its own
# folder, so an installed tree needs no LUA_PATH (and may be moved).
PREFIX     ?= /usr/local
BINDIR     ?= $(PREFIX)/bin
LIBDIR     ?= $(PREFIX)/lib
INCLUDEDIR ?= $(PREFIX)/include
MAN1DIR    ?= $(PREFIX)/share/man/man1
ASDATADIR  ?= $(PREFIX)/share/activeshell
AS_VER     := $(shell sed -n 's/.*AS_VERSION "\([^"]*\)".*/\1/p' include/activeshell.h)

.PHONY: install uninstall
# the folders reach tools/install.sh through the environment (exported
# target variables), never a command line: a name with a space or a quote
# is neither split nor run, and uninstall removes only install's files
install uninstall: export AS_PREFIX := $(PREFIX)
install uninstall: export AS_BINDIR := $(BINDIR)
install uninstall: export AS_LIBDIR := $(LIBDIR)
install uninstall: export AS_INCLUDEDIR := $(INCLUDEDIR)
install uninstall: export AS_MAN1DIR := $(MAN1DIR)
install uninstall: export AS_DATADIR := $(ASDATADIR)
install uninstall: export AS_DESTDIR := $(DESTDIR)
install: export AS_BUILD := $(BUILD)
install: export AS_VER := $(AS_VER)
install: export AS_OPENMP := $(OPENMP)
install: export AS_LAPACK = $(LAPACK_LIBS)
install: all
	@./tools/install.sh install

# Removes what install wrote; shared folders (bin, lib, ...) are left.
uninstall:
	@./tools/install.sh uninstall

# Memory and undefined-behaviour checks (issue 7), each in its own build
# tree so they never mix with build/: `make check-sanitize` (ASan + UBSan:
# the C tests, the Lua API and checkpoint tests, a short model run),
# `make check-valgrind` (a short run under valgrind; built for AVX2 at
# most, which valgrind decodes), `make fuzz` (libFuzzer with clang on the
# checkpoint reader and the key=value parser, FUZZ_TIME seconds each).
SAN_FLAGS := -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
FUZZ_TIME ?= 60
FUZZ_FLAGS := -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
.PHONY: check-sanitize check-valgrind fuzz c-tests
c-tests: $(C_TESTS)
activeshell-%: $(APP_OBJ) $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) -o $@ $(APP_OBJ) $(BUILD)/libactiveshell.a $(LIBS)
check-sanitize: deps
	@$(MAKE) --no-print-directory BUILD=build-san CFLAGS='$(SAN_FLAGS) $(MARCH)' activeshell-san c-tests
	@./tests/sanitize.sh
	@$(MAKE) --no-print-directory fuzz-smoke
# The API fuzzer (tests/fuzz_api.lua, its harness tests/fuzz_api.sh): FUZZ_N
# seeds from FUZZ_SEED (default: from the clock; the first is printed),
# FUZZ_PROGRAMS random programs of API calls each, under ASan/UBSan with
# ./activeshell-san (check-sanitize's build). A failing seed's program is
# kept (FUZZ_OUT, a folder) to replay. Not part of make test, which runs
# three fixed seeds (tests/test_fuzz_api.sh); check-sanitize runs a few.
FUZZ_N ?= 50
FUZZ_SEED ?=
FUZZ_PROGRAMS ?= 20
.PHONY: fuzz-api
fuzz-api: deps
	@$(MAKE) --no-print-directory BUILD=build-san CFLAGS='$(SAN_FLAGS) $(MARCH)' activeshell-san
	@sh tests/fuzz_api.sh $(FUZZ_N) $(FUZZ_PROGRAMS) $(FUZZ_SEED)
# The seeded fuzzers, each a Lua script of tests/ run for FUZZ_N seeds from
# FUZZ_SEED (default: from the clock; the first is printed) against
# ./activeshell-san, a failing draw kept in a folder; make test runs one
# fixed seed of each (tests/test_fuzz_*.sh). $(call seeded_fuzz,NAME,SCRIPT,DRAWS,OUT)
define seeded_fuzz
	@$(MAKE) --no-print-directory activeshell
	@$(MAKE) --no-print-directory BUILD=build-san CFLAGS='$(SAN_FLAGS) $(MARCH)' activeshell-san
	@s=$(or $(FUZZ_SEED),$$(date +%s)); echo "$(1): seeds $$s to $$((s + $(FUZZ_N) - 1))"; f=0; i=0; \
	while [ $$i -lt $(FUZZ_N) ]; do \
	    nice ./activeshell $(2) seed=$$((s + i)) n=$(3) keep=$(4) || f=1; \
	    i=$$((i + 1)); done; exit $$f
endef
# The REPL fuzzer (tests/fuzz_repl.lua): FUZZ_SESSIONS random REPL sessions a
# seed, fed on a pipe to ./activeshell-san -i; failing sessions in FUZZ_OUT.
FUZZ_SESSIONS ?= 20
FUZZ_OUT ?= build-san/fuzz-repl
# The terminal fuzzer (tests/fuzz_tty.lua): FUZZ_TTY_SESSIONS sessions a seed
# typed into tmux (line editing, Tab, history, resizes, Ctrl-C at random
# moments); a failing session's keys and last screen in FUZZ_TTY_OUT
# (replay=FILE types them again).
FUZZ_TTY_SESSIONS ?= 4
FUZZ_TTY_OUT ?= build-san/fuzz-tty
# The sweep and output fuzzer (tests/fuzz_sweep.lua): FUZZ_CASES random
# sweeps (runs, merge=, emit=), output and picture calls a seed, each a
# program in a folder of its own, some with SIGINT or SIGTERM at a random
# moment; a failing case's command in FUZZ_SWEEP_OUT.
FUZZ_CASES ?= 20
FUZZ_SWEEP_OUT ?= build-san/fuzz-sweep
# The restart fuzzer (tests/fuzz_resume.lua): FUZZ_RESUME_CASES random model
# runs a seed, each run whole and again stopped at drawn moments (SIGINT,
# SIGTERM, SIGKILL, a tmax cut) and resumed in two or three parts: every
# field of the result line but wall_s, and every out= row, the whole run's.
# With ./activeshell (bits, not memory); a failing case's commands in
# FUZZ_RESUME_OUT.
FUZZ_RESUME_CASES ?= 10
FUZZ_RESUME_OUT ?= build/fuzz-resume
.PHONY: fuzz-resume
fuzz-resume: all
	@s=$(or $(FUZZ_SEED),$$(date +%s)); echo "fuzz-resume: seeds $$s to $$((s + $(FUZZ_N) - 1))"; f=0; i=0; \
	while [ $$i -lt $(FUZZ_N) ]; do \
	    nice ./activeshell tests/fuzz_resume.lua seed=$$((s + i)) n=$(FUZZ_RESUME_CASES) keep=$(FUZZ_RESUME_OUT) || f=1; \
	    i=$$((i + 1)); done; exit $$f
.PHONY: fuzz-repl fuzz-tty fuzz-sweep
fuzz-repl: deps
	$(call seeded_fuzz,fuzz-repl,tests/fuzz_repl.lua,$(FUZZ_SESSIONS),$(FUZZ_OUT))
fuzz-tty: deps
	$(call seeded_fuzz,fuzz-tty,tests/fuzz_tty.lua,$(FUZZ_TTY_SESSIONS),$(FUZZ_TTY_OUT))
fuzz-sweep: deps
	$(call seeded_fuzz,fuzz-sweep,tests/fuzz_sweep.lua,$(FUZZ_CASES),$(FUZZ_SWEEP_OUT))
check-valgrind: deps
	@./tools/deps.sh valgrind
	@$(MAKE) --no-print-directory BUILD=build-vg MARCH="$$(./tools/march.sh | sed s/v4/v3/)" activeshell-vg
	valgrind -q --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect,possible \
	    ./activeshell-vg tests/valgrind_run.lua
build-fuzz/%: tests/fuzz/%.c $(CORE_SRC) include/activeshell.h $(wildcard src/core/*.h)
	@./tools/deps.sh clang libclang-rt-14-dev
	@mkdir -p build-fuzz
	clang -std=c11 -D_GNU_SOURCE -Iinclude $(PRIV_INC) $(MARCH) $(FUZZ_FLAGS) -o $@ $< $(CORE_SRC) $(FUZZ_MORE) \
	    $(shell pkg-config --cflags --libs lua5.4) $(LAPACK_LIBS) -lm
# the parser's target runs lua/activeshell/args.lua, whose messages need
# the binding's module (activeshell.core: util.nearest)
build-fuzz/fuzz_args: FUZZ_MORE = $(wildcard src/lua/*.c)
build-fuzz/fuzz_args: $(wildcard src/lua/*.c)
# valid checkpoints to start from (explicit rule: a program of its own)
build-fuzz/seeds: tests/fuzz/seeds.c $(CORE_SRC) include/activeshell.h $(wildcard src/core/*.h)
	@./tools/deps.sh clang libclang-rt-14-dev
	@mkdir -p build-fuzz
	clang -std=c11 -D_GNU_SOURCE -Iinclude $(PRIV_INC) $(MARCH) -g -O1 -o $@ $< $(CORE_SRC) $(LAPACK_LIBS) -lm
# The fuzz targets built and run briefly (in check-sanitize, so that they
# cannot rot unseen: fuzz_args aborted at its first input once args.lua
# needed the binding's module). New inputs go to build-fuzz/, never tests/.
.PHONY: fuzz-smoke
fuzz-smoke: build-fuzz/fuzz_checkpoint build-fuzz/fuzz_args build-fuzz/seeds
	@mkdir -p build-fuzz/corpus-checkpoint build-fuzz/corpus-args
	@build-fuzz/seeds build-fuzz/corpus-checkpoint
	@build-fuzz/fuzz_checkpoint -runs=20000 -timeout=10 -rss_limit_mb=2048 -artifact_prefix=build-fuzz/ \
	    build-fuzz/corpus-checkpoint 2> build-fuzz/smoke-checkpoint.log || { tail -20 build-fuzz/smoke-checkpoint.log; exit 1; }
	@build-fuzz/fuzz_args -runs=20000 -timeout=10 -artifact_prefix=build-fuzz/ -dict=tests/fuzz/args.dict \
	    build-fuzz/corpus-args tests/fuzz/args-seeds 2> build-fuzz/smoke-args.log || { tail -20 build-fuzz/smoke-args.log; exit 1; }
	@echo "fuzz-smoke: the checkpoint reader and the key=value parser, 20000 inputs each: no failure"
fuzz: build-fuzz/fuzz_checkpoint build-fuzz/fuzz_args build-fuzz/seeds
	@mkdir -p build-fuzz/corpus-checkpoint build-fuzz/corpus-args
	build-fuzz/seeds build-fuzz/corpus-checkpoint
	build-fuzz/fuzz_checkpoint -max_total_time=$(FUZZ_TIME) -timeout=10 -rss_limit_mb=2048 -artifact_prefix=build-fuzz/ \
	    -print_final_stats=1 build-fuzz/corpus-checkpoint
	build-fuzz/fuzz_args -max_total_time=$(FUZZ_TIME) -timeout=10 -artifact_prefix=build-fuzz/ -dict=tests/fuzz/args.dict \
	    -print_final_stats=1 build-fuzz/corpus-args tests/fuzz/args-seeds
