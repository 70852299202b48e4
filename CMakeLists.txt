# eigenquad: spectral surface quadrangulation (Dong et al. 2006).
# One project, two builds:
#   native (gcc/clang): core library, `eigenquad` CLI, gtest suite (ctest), benchmarks
#   Emscripten (emcmake / preset "wasm"): core library + Embind module in wasm/
cmake_minimum_required(VERSION 3.20)
project(eigenquad VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(EIGENQUAD_BUILD_TESTS "Build the gtest suite" ON)
option(EIGENQUAD_BUILD_BENCH "Build the benchmarks" ON)
option(EIGENQUAD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EIGENQUAD_WASM_THREADS "Emscripten only: build with pthreads, so the eigensolver runs two threads (preset wasm-threads)" OFF)
option(EIGENQUAD_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; see preset fuzz)" OFF)

if(EIGENQUAD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- third-party headers (all from Debian packages) -------------------------------------
if(EMSCRIPTEN)
  # find_package cannot see host packages under the Emscripten toolchain, and -I/usr/include
  # would pull in host glibc headers. A folder of symlinks to the header-only libraries works.
  set(EQ_HOST_HEADERS ${CMAKE_BINARY_DIR}/host-headers)
  file(MAKE_DIRECTORY ${EQ_HOST_HEADERS})
  foreach(dir eigen3/Eigen eigen3/unsupported Spectra nlohmann)
    get_filename_component(name ${dir} NAME)
    if(NOT EXISTS /usr/include/${dir})
      message(FATAL_ERROR "/usr/include/${dir} not found: install libeigen3-dev libspectra-dev nlohmann-json3-dev")
    endif()
    if(NOT EXISTS ${EQ_HOST_HEADERS}/${name})
      file(CREATE_LINK /usr/include/${dir} ${EQ_HOST_HEADERS}/${name} SYMBOLIC)
    endif()
  endforeach()
  add_library(eq_thirdparty INTERFACE)
  target_include_directories(eq_thirdparty SYSTEM INTERFACE ${EQ_HOST_HEADERS})
  # Exceptions are off by default under Emscripten (a throw aborts even inside try): the
  # core does not throw, but the allocator and the JSON library can, so keep them catchable.
  if(EIGENQUAD_WASM_THREADS)
    # Every object of a shared-memory module must be built with atomics: the whole build.
    # Emscripten 3.1.6's prebuilt threaded C++ runtime (libc++abi-mt-except) matches a throw
    # to its catch by type only under JavaScript-based exceptions: with -fwasm-exceptions
    # every exception reaches catch (...) alone (a cancel would read "unknown exception").
    add_compile_options(-pthread -fexceptions -msimd128)
    add_link_options(-pthread -fexceptions)
  else()
    add_compile_options(-fwasm-exceptions -msimd128)
    add_link_options(-fwasm-exceptions)
  endif()
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(spectra REQUIRED)
  find_package(nlohmann_json 3.10 REQUIRED)
  add_library(eq_thirdparty INTERFACE)
  target_link_libraries(eq_thirdparty INTERFACE Eigen3::Eigen Spectra::Spectra nlohmann_json::nlohmann_json)
endif()

add_subdirectory(core)

if(EMSCRIPTEN)
  add_subdirectory(wasm)
else()
  if(EIGENQUAD_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(EIGENQUAD_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
  if(EIGENQUAD_FUZZ)
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      add_subdirectory(tests/fuzz)
    else()
      message(WARNING "EIGENQUAD_FUZZ needs clang (libFuzzer); ${CMAKE_CXX_COMPILER_ID} found, fuzz targets skipped")
    endif()
  endif()
endif()
