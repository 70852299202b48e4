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
