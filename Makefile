# eigenquad: thin front over CMake presets and npm. The two commands a user needs:
#   make run    build what is needed and serve the web app (PORT=8377 by default)
#   make test   build and run every test: native ctest, WASM under node, headless Chromium
# Everything installs its missing Debian and npm packages first (see scripts/ensure-packages.sh).
SHELL := /bin/bash
PORT ?= 8377
JOBS ?= $(shell nproc)
export NODE_PATH := /usr/share/nodejs

.PHONY: run test cli native wasm web deps-native deps-wasm deps-web deps-browser \
        test-native test-wasm test-e2e test-asan bench clean deps-fuzz fuzz-build fuzz test-fuzz

run: web
	node scripts/serve.mjs --port $(PORT)

test: test-native test-asan test-fuzz test-wasm test-e2e
	@echo "make test: all suites passed"

# ---- native --------------------------------------------------------------------------
deps-native:
	@scripts/ensure-packages.sh native

native cli: deps-native
	cmake --preset native >/dev/null
	cmake --build --preset native -j $(JOBS)

test-native: native
	ctest --preset native -j $(JOBS)

test-asan: deps-native
	cmake --preset asan >/dev/null
	cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS)

# ---- fuzzing (libFuzzer, clang) --------------------------------------------------------
# make fuzz [FUZZ_SECONDS=600]: runs tests/fuzz/fuzz_readers on a copy of the seed corpus in
# build/fuzz/corpus-run (new inputs accumulate there, the repo stays clean); a crashing input
# is written to build/fuzz/artifacts/ and the target fails. test-fuzz is the short CI run.
FUZZ_SECONDS ?= 60
FUZZ_DIR := build/fuzz
# Where the run starts from and collects new inputs; test-fuzz uses a fresh copy of the seeds,
# so the short run replays the committed corpus only (a corpus grown by long runs of the
# whole pipeline takes minutes to replay).
FUZZ_CORPUS ?= $(FUZZ_DIR)/corpus-run
deps-fuzz:
	@scripts/ensure-packages.sh fuzz

fuzz-build: deps-fuzz
	cmake --preset fuzz >/dev/null
	cmake --build --preset fuzz -j $(JOBS)

fuzz: fuzz-build
	@mkdir -p $(FUZZ_CORPUS) $(FUZZ_DIR)/artifacts
	@cp -n tests/fuzz/corpus/* $(FUZZ_CORPUS)/
	@echo "fuzz: fuzz_readers for $(FUZZ_SECONDS) s (log: $(FUZZ_DIR)/fuzz.log)"
	@set -o pipefail; status=0; \
	  $(FUZZ_DIR)/tests/fuzz/fuzz_readers -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=2048 \
	    -max_len=4096 -print_final_stats=1 -artifact_prefix=$(FUZZ_DIR)/artifacts/ \
	    $(FUZZ_CORPUS) >$(FUZZ_DIR)/fuzz.log 2>&1 || status=$$?; \
	  grep -E '^#[0-9]+[[:space:]]+(INITED|DONE)|^stat::|ERROR|SUMMARY|Test unit written|^artifact_prefix' $(FUZZ_DIR)/fuzz.log; \
	  if (( status != 0 )); then echo "fuzz: FAILED (exit $$status), see $(FUZZ_DIR)/fuzz.log" >&2; exit 1; fi; \
	  echo "fuzz: no crash in $(FUZZ_SECONDS) s; corpus: $$(ls $(FUZZ_CORPUS) | wc -l) inputs"

test-fuzz:
	@rm -rf $(FUZZ_DIR)/corpus-ci
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=30 FUZZ_CORPUS=$(FUZZ_DIR)/corpus-ci

SHARED_MESHES ?= ../shared/meshes
bench: native
	build/native/bench/eq_bench_io
	build/native/bench/eq_bench_complex --runs 3
	@if [ -d $(SHARED_MESHES) ]; then build/native/bench/eq_bench_remesh --runs 5 \
	  $(SHARED_MESHES)/bunny00.off $(SHARED_MESHES)/fandisk.off $(SHARED_MESHES)/elephant.off; \
	  else echo "bench: no $(SHARED_MESHES), eq_bench_remesh skipped"; fi

# ---- WebAssembly ---------------------------------------------------------------------
deps-wasm:
	@scripts/ensure-packages.sh wasm

# Two builds of the module: build/wasm (one solver thread, any page) and build/wasm-threads
# (pthreads: two solver threads where the page is cross-origin isolated, and under node).
wasm: deps-wasm
	cmake --preset wasm >/dev/null
	cmake --build --preset wasm -j $(JOBS)
	cmake --preset wasm-threads >/dev/null
	cmake --build --preset wasm-threads -j $(JOBS)

# ---- web app -------------------------------------------------------------------------
deps-web: deps-wasm
	@scripts/ensure-packages.sh web
	@if [ ! -d node_modules ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then \
	  npm ci --no-audit --no-fund; fi

web: wasm deps-web
	npx vite build --logLevel warn

test-wasm: wasm deps-web
	node --test tests/wasm/
	EIGENQUAD_WASM_DIR=build/wasm-threads node --test tests/wasm/

deps-browser:
	@scripts/ensure-packages.sh browser

test-e2e: web deps-browser
	node --test --test-concurrency=1 tests/e2e/

clean:
	rm -rf build web/dist test-output
