# The Embind module: build/wasm/eigenquad.mjs + eigenquad.wasm (ES6 factory).
add_executable(eigenquad_wasm bindings.cpp)
target_link_libraries(eigenquad_wasm PRIVATE eigenquad_core)
set_target_properties(eigenquad_wasm PROPERTIES
  OUTPUT_NAME eigenquad SUFFIX ".mjs" RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_options(eigenquad_wasm PRIVATE
  --bind
  -sMODULARIZE=1 -sEXPORT_ES6=1 -sEXPORT_NAME=createEigenquadModule
  # web + worker only: the same .mjs loads in node when the caller passes { wasmBinary }.
  -sENVIRONMENT=web,worker
  -sALLOW_MEMORY_GROWTH=1 -sINITIAL_MEMORY=32MB -sMAXIMUM_MEMORY=4GB
  -sTOTAL_STACK=1MB
  -sFILESYSTEM=0
)
if(EIGENQUAD_WASM_THREADS)
  # One pre-started worker for the solver's second thread (std::thread must find it ready: a
  # worker started on demand needs the event loop the blocked caller holds). STRICT=2: a thread
  # beyond the pool fails to start (the solver then runs on one) instead of waiting forever.
  # node too, for the tests and the benchmark (eigenquad.worker.js runs under worker_threads).
  target_link_options(eigenquad_wasm PRIVATE
    -sPTHREAD_POOL_SIZE=1 -sPTHREAD_POOL_SIZE_STRICT=2 -sDEFAULT_PTHREAD_STACK_SIZE=1MB
    -sENVIRONMENT=web,worker,node -Wno-pthreads-mem-growth
    # under node: leave uncaught exceptions and rejections to the embedder (node:test)
    -sNODEJS_CATCH_EXIT=0 -sNODEJS_CATCH_REJECTION=0
  )
  # eigenquad.worker.js is a classic script (CommonJS under node), not an ES module as the
  # repository's package.json would make every .js below it.
  file(WRITE ${CMAKE_BINARY_DIR}/package.json "{\"type\": \"commonjs\"}\n")
endif()
