# eigenquad: thin front over CMake presets and npm. The two commands a user needs:
#   make run    build what is needed and serve the web app (PORT=8377 by default)
#   make test   build and run every test: native ctest, WASM under node, headless Chromium
# Everything installs its missing Debian and npm packages first (see scripts/ensure-packages.sh).
SHELL := /bin/bash
PORT ?= 8377
JOBS ?= $(shell nproc)
export NODE_PATH := /usr/share/nodejs

.PHONY: run test cli native wasm web deps-native deps-wasm deps-web deps-browser \
        test-native test-wasm test-e2e test-asan bench clean

run: web
	node scripts/serve.mjs --port $(PORT)

test: test-native test-asan test-wasm test-e2e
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

bench: native
	build/native/bench/eq_bench_io

# ---- WebAssembly ---------------------------------------------------------------------
deps-wasm:
	@scripts/ensure-packages.sh wasm

wasm: deps-wasm
	cmake --preset wasm >/dev/null
	cmake --build --preset wasm -j $(JOBS)

# ---- web app -------------------------------------------------------------------------
deps-web: deps-wasm
	@scripts/ensure-packages.sh web
	@if [ ! -d node_modules ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then \
	  npm ci --no-audit --no-fund; fi

web: wasm deps-web
	npx vite build --logLevel warn

test-wasm: wasm deps-web
	node --test tests/wasm/

deps-browser:
	@scripts/ensure-packages.sh browser

test-e2e: web deps-browser
	node --test --test-concurrency=1 tests/e2e/

clean:
	rm -rf build web/dist test-output
