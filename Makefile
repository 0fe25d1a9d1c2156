# rtbush: top-level driver. The real build is CMake; these targets are the set-up commands.
BUILD ?= build
JOBS  ?= $(shell nproc)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: all deps web-deps build demo test test-sanitize bench figures tire-figures handling clean format soak cockpit

all: build

deps:
	@tools/deps.sh

# The cockpit's npm packages (three.js, esbuild, playwright-core) from the pinned
# clients/web/app/package-lock.json, when node_modules is missing (npm registry access, once);
# without npm the web app is not built and its browser tests skip.
WEB_APP = clients/web/app
web-deps: deps
	@if [ -d $(WEB_APP)/node_modules ]; then :; \
	elif command -v npm >/dev/null; then (cd $(WEB_APP) && npm ci --no-audit --no-fund) && \
	  if [ -f $(BUILD)/CMakeCache.txt ]; then cmake -S . -B $(BUILD) >/dev/null; fi; \
	else echo "npm not found: the cockpit web app is not built, its browser tests skip (Debian: npm)"; fi

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

demo: web-deps build
	@tools/demo.sh $(BUILD)

# The browser cockpit (README, "The browser cockpit"): server, bridge and page in the namespace.
cockpit: web-deps build
	@tools/cockpit.sh $(BUILD)

test: web-deps build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The suite under AddressSanitizer + UndefinedBehaviorSanitizer, in its own build tree, less the
# tests labelled `slow` (long simulations of code the other tests also run: CMakeLists.txt);
# make test-sanitize SANITIZE_CTEST= runs them too.
# The allocation-count test cases (tests/rb_alloc_count.h) report themselves skipped there;
# tests/lsan.supp holds the one known leak (lcm's, on a failed decode).
SANITIZE_BUILD ?= build-sanitize
SANITIZE_CTEST ?= -LE slow
SANITIZE_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
               UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
               LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp

test-sanitize: deps
	cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRB_SANITIZE=ON -DRB_WERROR=ON
	cmake --build $(SANITIZE_BUILD) -j $(JOBS)
	cd $(SANITIZE_BUILD) && $(SANITIZE_ENV) ctest --output-on-failure -j $(JOBS) $(SANITIZE_CTEST)

# The measuring instrument (docs/performance.md): figures printed, bench/results.json,
# docs/figures/perf_*.png; the full run refreshes the table of docs/performance.md.
# make bench BENCH_QUICK=1: the same in about a minute (the document and its plots are left
# alone; plots in $(BUILD)/bench-out/figures).
BENCH_QUICK ?= 0
bench: build
	@BENCH_QUICK=$(BENCH_QUICK) tools/bench.sh $(BUILD)

figures: build
	@tools/figures.sh $(BUILD)

# The Magic Formula tire's curves of docs/vehicle.md (docs/figures/tire_mf61_*.png)
tire-figures: build
	@tools/tire_figures.sh $(BUILD)

# The handling suite (docs/handling.md): every test of config/handling/ on the ideal, bushing and
# compliant cars, JSON and CSV in $(BUILD)/handling, plots docs/figures/handling_*.png, the
# tables in $(BUILD)/handling/summary.md. Exit 3 while a variant fails a criterion.
handling: build
	@tools/handling.sh $(BUILD)

# The reliability soak (tests/reliability/test_soak_netns.sh) for SOAK_SECONDS (default 10 min;
# the ctest suite runs it for 60 s: ctest -L soak).
SOAK_SECONDS ?= 600
soak: build
	RB_SOAK_SECONDS=$(SOAK_SECONDS) bash tests/reliability/test_soak_netns.sh $(BUILD)

# libFuzzer (fuzz/README.md): every fuzz/ target built with clang in its own tree, each run for
# FUZZ_SECONDS; exit 1 on any finding. Their corpora and crashers also run in make test.
.PHONY: fuzz
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
fuzz: deps
	FUZZ_SECONDS=$(FUZZ_SECONDS) tools/fuzz.sh $(FUZZ_BUILD) $(JOBS)

format:
	clang-format -i $$(git ls-files '*.c' '*.h')

clean:
	rm -rf $(BUILD)
