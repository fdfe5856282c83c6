# The two commands of README.md:
#   make demo  - install what is missing, build Release (-j2), run the main job on the embedded
#                default (the simulated dim meeting-room flight approaching chairs).
#   make test  - install what is missing, build, run every test with ctest (realdata included
#                where ../shared/data exists).
# Also: make build, make test-asan (ASan + UBSan), make test-tsan, make bench, make clean.
JOBS ?= 2
.PHONY: deps deps-browser build demo test test-asan test-tsan bench clean

deps:
	@scripts/install-deps.sh

# The tests also need Debian's chromium (the ground station's browser test).
deps-browser:
	@scripts/install-deps.sh --browser

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j$(JOBS)

demo: build
	@scripts/demo.sh

test: deps-browser build
	@ctest --preset release -j$(JOBS)

test-asan: deps-browser
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j$(JOBS)
	@ctest --preset asan -j$(JOBS)

# ThreadSanitizer on the code that runs threads: the mapper thread (threaded System runs) and the
# prefetching frame source. Only those test binaries are built, to keep CI within its time.
TSAN_TARGETS = aeroptam_integration_tests aeroptam_io_tests aeroptam_station_tests
TSAN_TESTS = SystemSim\.Threaded|PrefetchingSource|StationServer|Playback
test-tsan: deps
	@cmake --preset tsan >/dev/null
	@cmake --build --preset tsan -j$(JOBS) --target $(TSAN_TARGETS)
	@ctest --preset tsan -j$(JOBS) -R '$(TSAN_TESTS)'

# Every Google Benchmark executable; BENCH_ARGS go to each (e.g. --benchmark_filter=tum_fr1).
bench: build
	@scripts/bench.sh $(BENCH_ARGS)

clean:
	rm -rf build
