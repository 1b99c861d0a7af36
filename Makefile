# The README's two commands: `make demo` and `make test`. Both install what is missing
# (Debian 12, as root), build into build/ (Release) and then run.
BUILD ?= build
JOBS  ?= $(shell nproc)
MAKEFLAGS += --no-print-directory

.PHONY: all setup configure build demo test bench fuzz clean

all: build

setup:
	@scripts/setup-debian.sh

configure: setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD) -j$(JOBS)

demo: build
	$(BUILD)/natlab demo

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

bench: build
	@scripts/bench.sh $(BUILD)

fuzz: setup
	@scripts/fuzz-bvh.sh

clean:
	rm -rf $(BUILD)
