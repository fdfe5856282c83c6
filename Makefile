# The two commands of README.md:
#   make demo  - install what is missing, build Release (-j2), run the main job on the embedded
#                default (the simulated dim meeting-room flight approaching chairs).
#   make test  - install what is missing, build, run every test with ctest (realdata included
#                where ../shared/data exists).
# Also: make build, make test-asan (ASan + UBSan), make test-tsan, make bench, make clean.
JOBS ?= 2
.PHONY: deps build demo test test-asan test-tsan bench clean

deps:
	@scripts/install-deps.sh

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j$(JOBS)

demo: build
	@scripts/demo.sh

test: build
	@ctest --preset release -j$(JOBS)

test-asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j$(JOBS)
	@ctest --preset asan -j$(JOBS)

test-tsan: deps
	@cmake --preset tsan >/dev/null
	@cmake --build --preset tsan -j$(JOBS)
	@ctest --preset tsan -j$(JOBS)

bench: build
	@scripts/bench.sh

clean:
	rm -rf build
