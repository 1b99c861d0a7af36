# The README's two commands: `make demo` and `make test`. Both install what is missing
# (Debian 12, as root), build into build/ (Release) and then run.
BUILD ?= build
JOBS  ?= $(shell nproc)
MAKEFLAGS += --no-print-directory

.PHONY: all setup configure build demo test bench fuzz sanitize format check-format clean

all: build

setup:
	@scripts/setup-debian.sh

# NATLAB_WERROR (warnings are errors) is on for `make test` and CI, and left as it is otherwise,
# so a user's `make demo` with a newer compiler never fails on a new warning.
WERROR ?=
configure: setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(if $(WERROR),-DNATLAB_WERROR=$(WERROR)) >/dev/null

build: configure
	@cmake --build $(BUILD) -j$(JOBS)

demo: build
	$(BUILD)/natlab demo

test: WERROR = ON
test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

bench: build
	@scripts/bench.sh $(BUILD)

fuzz: setup
	@scripts/fuzz-bvh.sh

# The test suite under ASan + UBSan (build-asan/) and the threaded tests under TSan (build-tsan/).
sanitize: setup
	@scripts/sanitize.sh all

# .clang-format over the C++ tree; check-format (in .ci/run) fails on a file that differs.
format:
	@scripts/format.sh

check-format: setup
	@scripts/format.sh --check

clean:
	rm -rf $(BUILD)
