# activeshell: plain Makefile. `make` builds ./activeshell; `make test` runs
# the test suite; `make run` runs model 1 at a default pressure.
CC      ?= cc
BUILD   := build
PKGS    := lua5.4 libedit
# Threads for large networks (s.threads); `make OPENMP=` builds without.
OPENMP  ?= -fopenmp
WARN    := -Wall -Wextra -Wshadow -Wno-unused-parameter -Wstrict-prototypes $(if $(OPENMP),,-Wno-unknown-pragmas)
# AVX-512 or AVX2/FMA where the processor has them (the fast kernels vectorise over
# rings); IEEE semantics are kept: no -ffast-math, only errno is not set.
MARCH   ?= $(shell ./tools/march.sh)
OPT     ?= -O3 $(MARCH) -fno-math-errno
CFLAGS  ?= $(OPT) -g
ALL_CFLAGS = -std=c11 -D_GNU_SOURCE $(WARN) -Iinclude $(CFLAGS) $(OPENMP) $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
LIBS    = $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lm

# The core library is every src/*.c but the program's own files (the Lua
# binding lua_*.c, the REPL and main), so a new concern is a new file.
APP_SRC  := $(wildcard src/lua_*.c) src/repl.c src/main.c
CORE_SRC := $(filter-out $(APP_SRC),$(wildcard src/*.c))
C_TESTS  := $(patsubst tests/%.c,$(BUILD)/%,$(wildcard tests/test_*.c))
CORE_OBJ := $(CORE_SRC:src/%.c=$(BUILD)/%.o)
APP_OBJ  := $(APP_SRC:src/%.c=$(BUILD)/%.o)

.PHONY: all deps run test clean bench answer
all: deps activeshell

# System packages: installed with apt-get when missing and we are root,
# otherwise named exactly.
DEB_PKGS := liblua5.4-dev libedit-dev pkg-config gnuplot-nox tmux parallel bc
deps:
	@./tools/deps.sh $(DEB_PKGS)

$(BUILD)/%.o: src/%.c include/activeshell.h src/internal.h | $(BUILD)
	$(CC) $(ALL_CFLAGS) -c $< -o $@
$(BUILD):
	mkdir -p $(BUILD)

$(BUILD)/libactiveshell.a: $(CORE_OBJ)
	ar rcs $@ $^

activeshell: $(APP_OBJ) $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) -o $@ $(APP_OBJ) $(BUILD)/libactiveshell.a $(LIBS)

$(BUILD)/test_%: tests/test_%.c tests/tap.h $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) -Isrc -o $@ $< $(BUILD)/libactiveshell.a -lm

run: all
	./activeshell scripts/model1.lua p=0.05

test: all $(C_TESTS)
	@./tests/run.sh

# Benchmarks: ratios measured side by side in one process (never a timed test).
$(BUILD)/bench_step: bench/bench_step.c $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) -Isrc -o $@ $< $(BUILD)/libactiveshell.a -lm
bench: all $(BUILD)/bench_step
	./$(BUILD)/bench_step
	./activeshell bench/lua_overhead.lua
	./activeshell bench/fire_ratio.lua
	./bench/sweep_speedup.sh

# Charts of the numerics (scripts/chart_*.lua; chart_lib.lua is their
# helper): PNG, SVG and CSV in figures/numerics/. Minutes, not a test.
CHARTS := $(filter-out scripts/chart_lib.lua,$(wildcard scripts/chart_*.lua))
.PHONY: chart
chart: all
	@for c in $(CHARTS); do echo "./activeshell $$c"; ./activeshell $$c || exit 1; done

# The reproduction of the paper (scripts/figures/): every figure, movie,
# critical pressure and the claims table into figures/ (README.md), about
# 25 minutes on 2 shared cores (PNG, GIF, CSV; the PNGs and GIFs are committed); it also writes tests/reference/figures.csv, which
# figures-quick (about a minute, at dt = 1e-2) checks.
.PHONY: figures figures-quick
figures: all
	@t0=$$(date +%s); ./activeshell -q scripts/figures/all.lua && echo "make figures: $$(( $$(date +%s) - t0 )) s"
figures-quick: all
	./activeshell -q scripts/figures/quick.lua

# Time to an answer (issue 6): whole curves and located transitions.
answer: all
	./activeshell scripts/time_to_answer.lua model=model1 p_lo=0.05 p_hi=0.09 step=0.001
	./activeshell scripts/time_to_answer.lua model=model3 p_lo=0.02 p_hi=0.4 step=0.01

clean:
	rm -rf $(BUILD) activeshell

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
install: all
	install -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(LIBDIR)/pkgconfig $(DESTDIR)$(INCLUDEDIR) \
	    $(DESTDIR)$(MAN1DIR) $(DESTDIR)$(ASDATADIR)/lua/activeshell $(DESTDIR)$(ASDATADIR)/scripts \
	    $(DESTDIR)$(ASDATADIR)/examples
	install -m 755 activeshell $(DESTDIR)$(BINDIR)/activeshell
	install -m 644 $(BUILD)/libactiveshell.a $(DESTDIR)$(LIBDIR)/libactiveshell.a
	install -m 644 include/activeshell.h $(DESTDIR)$(INCLUDEDIR)/activeshell.h
	install -m 644 man/activeshell.1 $(DESTDIR)$(MAN1DIR)/activeshell.1
	install -m 644 lua/activeshell/*.lua $(DESTDIR)$(ASDATADIR)/lua/activeshell/
	cp -R scripts/. $(DESTDIR)$(ASDATADIR)/scripts/
	if [ -d examples ]; then cp -R examples/. $(DESTDIR)$(ASDATADIR)/examples/; fi
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(LIBDIR)|' -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|' \
	    -e 's|@VERSION@|$(AS_VER)|' -e 's|@OPENMP@|$(OPENMP)|' tools/activeshell.pc.in > $(DESTDIR)$(LIBDIR)/pkgconfig/activeshell.pc

# Removes what install wrote; shared folders (bin, lib, ...) are left.
uninstall:
	rm -f $(DESTDIR)$(BINDIR)/activeshell $(DESTDIR)$(LIBDIR)/libactiveshell.a \
	    $(DESTDIR)$(INCLUDEDIR)/activeshell.h $(DESTDIR)$(MAN1DIR)/activeshell.1 \
	    $(DESTDIR)$(LIBDIR)/pkgconfig/activeshell.pc
	rm -rf $(DESTDIR)$(ASDATADIR)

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
check-valgrind: deps
	@./tools/deps.sh valgrind
	@$(MAKE) --no-print-directory BUILD=build-vg MARCH="$$(./tools/march.sh | sed s/v4/v3/)" activeshell-vg
	valgrind -q --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect,possible \
	    ./activeshell-vg tests/valgrind_run.lua
build-fuzz/%: tests/fuzz/%.c $(CORE_SRC) include/activeshell.h src/internal.h
	@./tools/deps.sh clang libclang-rt-14-dev
	@mkdir -p build-fuzz
	clang -std=c11 -D_GNU_SOURCE -Iinclude -Isrc $(MARCH) $(FUZZ_FLAGS) -o $@ $< $(CORE_SRC) \
	    $(shell pkg-config --cflags --libs lua5.4) -lm
# valid checkpoints to start from (explicit rule: a program of its own)
build-fuzz/seeds: tests/fuzz/seeds.c $(CORE_SRC) include/activeshell.h src/internal.h
	@./tools/deps.sh clang libclang-rt-14-dev
	@mkdir -p build-fuzz
	clang -std=c11 -D_GNU_SOURCE -Iinclude -Isrc $(MARCH) -g -O1 -o $@ $< $(CORE_SRC) -lm
fuzz: build-fuzz/fuzz_checkpoint build-fuzz/fuzz_args build-fuzz/seeds
	@mkdir -p build-fuzz/corpus-checkpoint build-fuzz/corpus-args
	build-fuzz/seeds build-fuzz/corpus-checkpoint
	build-fuzz/fuzz_checkpoint -max_total_time=$(FUZZ_TIME) -timeout=10 -rss_limit_mb=2048 -artifact_prefix=build-fuzz/ \
	    -print_final_stats=1 build-fuzz/corpus-checkpoint
	build-fuzz/fuzz_args -max_total_time=$(FUZZ_TIME) -timeout=10 -artifact_prefix=build-fuzz/ -dict=tests/fuzz/args.dict \
	    -print_final_stats=1 build-fuzz/corpus-args tests/fuzz/args-seeds
