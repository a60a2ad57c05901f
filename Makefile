# activeshell: plain Makefile. `make` builds ./activeshell; `make test` runs
# the test suite; `make run` runs model 1 at a default pressure.
CC      ?= cc
BUILD   := build
PKGS    := lua5.4 libedit
WARN    := -Wall -Wextra -Wshadow -Wno-unused-parameter -Wstrict-prototypes
OPT     ?= -O2 -march=x86-64-v2
CFLAGS  ?= $(OPT) -g
ALL_CFLAGS = -std=c11 -D_GNU_SOURCE $(WARN) -Iinclude $(CFLAGS) $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
LIBS    = $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lm

# The core library is every src/*.c but the program's own files (the Lua
# binding lua_*.c, the REPL and main), so a new concern is a new file.
APP_SRC  := $(wildcard src/lua_*.c) src/repl.c src/main.c
CORE_SRC := $(filter-out $(APP_SRC),$(wildcard src/*.c))
C_TESTS  := $(patsubst tests/%.c,$(BUILD)/%,$(wildcard tests/test_*.c))
CORE_OBJ := $(CORE_SRC:src/%.c=$(BUILD)/%.o)
APP_OBJ  := $(APP_SRC:src/%.c=$(BUILD)/%.o)

.PHONY: all deps run test clean bench
all: deps activeshell

# System packages: installed with apt-get when missing and we are root,
# otherwise named exactly.
DEB_PKGS := liblua5.4-dev libedit-dev pkg-config gnuplot-nox tmux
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

$(BUILD)/test_%: tests/test_%.c $(BUILD)/libactiveshell.a
	$(CC) $(ALL_CFLAGS) -Isrc -o $@ $< $(BUILD)/libactiveshell.a -lm

run: all
	./activeshell scripts/model1.lua p=0.05

test: all $(C_TESTS)
	@./tests/run.sh

clean:
	rm -rf $(BUILD) activeshell
