add_library(eigenquad_core STATIC
  src/result.cpp
  src/mesh_io.cpp
  src/mesh_report.cpp
  src/generate.cpp
  src/operators.cpp
  src/eigenbasis.cpp
  src/pipeline.cpp
  src/morse_smale.cpp
  src/simplify.cpp
  src/platform.cpp
  src/quad_quality.cpp
  src/optimize.cpp
  src/quadrangulate.cpp
  src/boundary.cpp
  src/remesh.cpp
  src/quad_ops.cpp
  src/reference_surface.cpp
  src/fit.cpp
  src/detail/triangle_grid.cpp
  src/detail/basis_sweep.cpp
)
target_include_directories(eigenquad_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(eigenquad_core PUBLIC eq_thirdparty)
if(NOT EMSCRIPTEN)
  # the eigensolver's second thread (std::thread); the WebAssembly build runs one
  find_package(Threads REQUIRED)
  target_link_libraries(eigenquad_core PUBLIC Threads::Threads)
endif()
target_compile_options(eigenquad_core PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter>)
# detail::CompactLdlt (included only here) gives the bits of Eigen's SimplicialLDLT because it does
# the same multiplications and subtractions in the same order; a compiler allowed to fuse a
# product into a subtraction (an FMA, on targets that have one: -march=native, aarch64) would
# fuse differently in the two (review, session 14: clang fuses `d -= l * yi`, GCC -O2 vectorizes
# the grouped sweep without the fusions it makes in Eigen's loop). No contraction in this file.
# detail/basis_sweep.cpp fixes its order of operations so that its AVX2 and baseline clones agree
# bit for bit: no contraction there either.
set_source_files_properties(src/eigenbasis.cpp src/detail/basis_sweep.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>")

if(NOT EMSCRIPTEN)
  find_package(CLI11 2.1 REQUIRED)
  add_executable(eigenquad cli/main.cpp)
  target_link_libraries(eigenquad PRIVATE eigenquad_core CLI11::CLI11)
  # build/native/eigenquad, the path the README names
  set_target_properties(eigenquad PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()
# GCC's SLP vectorizer packs the relaxation's per-vertex scalar stores into 16-byte loads that
# cannot be forwarded from the store buffer (perf: the hottest instructions were those loads);
# without it the same arithmetic, so the same bits, and bunny00's relaxation is ~20 % faster
# (0.107 -> 0.087 s, 5 alternated rounds; the loop vectorizer is untouched). Other sources: no change.
set_source_files_properties(src/quad_ops.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fno-tree-slp-vectorize>")
