find_package(GTest REQUIRED)
include(GoogleTest)

set(EQ_SHARED_MESHES "${CMAKE_SOURCE_DIR}/../shared/meshes" CACHE PATH
    "Folder of real meshes for regression tests (tests skip when it is absent)")

add_executable(eigenquad_tests
  core/test_mesh_io.cpp
  core/test_mesh_report.cpp
  core/test_shared_meshes.cpp
  core/test_eigenbasis.cpp
  core/test_basis_sweep.cpp
  core/test_pipeline.cpp
  core/test_morse_smale.cpp
  core/test_simplify.cpp
  core/test_quad_quality.cpp
  core/test_remesh.cpp
  core/test_quad_ops.cpp
  core/test_fit.cpp
  core/test_boundary.cpp
)
target_link_libraries(eigenquad_tests PRIVATE eigenquad_core GTest::gtest GTest::gtest_main)
# Tests of core/src/detail helpers include them; their own includes are relative to core/src.
target_include_directories(eigenquad_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
# The bit-for-bit comparisons of detail::CompactLdlt with Eigen's SimplicialLDLT and of
# detail::SweepKernels with their defined order (as in core/): no contraction.
set_source_files_properties(core/test_eigenbasis.cpp core/test_basis_sweep.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>")
target_compile_definitions(eigenquad_tests PRIVATE
  EQ_SHARED_MESHES="${EQ_SHARED_MESHES}" EQ_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
if(EIGENQUAD_SANITIZE)
  # The sanitizer run skips the slowest regression sweeps (2k and 10k quads on the shared meshes).
  target_compile_definitions(eigenquad_tests PRIVATE EQ_SANITIZED=1)
endif()
gtest_discover_tests(eigenquad_tests DISCOVERY_TIMEOUT 60)

# CLI contract: exit status and message for good and bad files.
set(EQ_CHECK ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_cli.cmake)
function(eq_cli_test name expected_exit expected_text)
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:eigenquad> -DEXPECT_EXIT=${expected_exit}
                   "-DEXPECT_TEXT=${expected_text}" "-DARGS=${ARGN}" -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                   -P ${EQ_CHECK})
endfunction()
# The same, and the output file `absent` must not exist afterwards (nor a temporary next to it).
function(eq_cli_test_no_output name expected_exit expected_text absent)
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:eigenquad> -DEXPECT_EXIT=${expected_exit}
                   "-DEXPECT_TEXT=${expected_text}" "-DARGS=${ARGN}" -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                   -DABSENT=${absent} -P ${EQ_CHECK})
endfunction()
set(D ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_test(NAME cli.huge_pages
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:eigenquad> -DMESH=${D}/torus.obj -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_huge_pages.cmake)
eq_cli_test(help 0 "info" --help)
eq_cli_test(info_help 0 "--json" info --help)
eq_cli_test(convert_help 0 "--ply-ascii" convert --help)
eq_cli_test(info_json 0 "\"genus\": 1" info --json ${D}/torus.obj)
eq_cli_test(info_text 0 "genus                 1" info ${D}/torus.obj)
eq_cli_test(missing_file 11 "cannot open" info ${D}/does-not-exist.off)
eq_cli_test(unknown_format 12 "format" info ${D}/garbage.bin)
eq_cli_test(empty_file 13 "empty" info ${D}/empty.off)
eq_cli_test(truncated 14 "truncated" info ${D}/truncated.off)
eq_cli_test(huge_count 16 "2000000000" info ${D}/huge_count.off)
eq_cli_test(nan_coordinate 18 "line 3" info ${D}/nan.obj)
eq_cli_test(index_out_of_range 19 "vertex" info ${D}/bad_index.off)
eq_cli_test(convert_obj_to_ply 0 "wrote" convert ${D}/torus.obj ${CMAKE_CURRENT_BINARY_DIR}/torus_out.ply)
eq_cli_test(convert_bad_target 12 "format" convert ${D}/torus.obj ${CMAKE_CURRENT_BINARY_DIR}/torus_out.xyz)
eq_cli_test(no_subcommand 106 "subcommand")
eq_cli_test(eigs_help 0 "--band" eigs --help)
eq_cli_test(eigs_torus 0 "max residual" eigs ${D}/torus.obj --k 6 --field 1 --field-out ${CMAKE_CURRENT_BINARY_DIR}/torus_field1.txt --json ${CMAKE_CURRENT_BINARY_DIR}/torus_eigs.json)
eq_cli_test(eigs_band 0 "band around 5" eigs ${D}/torus.obj --band 5 --band-width 4)
eq_cli_test(eigs_k_too_large 25 "24 vertices" eigs ${D}/torus.obj --k 100)
eq_cli_test(eigs_bad_laplacian 25 "unknown Laplacian" eigs ${D}/torus.obj --laplacian foo)
eq_cli_test(eigs_field_not_computed 25 "--band 9" eigs ${D}/torus.obj --k 4 --field 9 --field-out ${CMAKE_CURRENT_BINARY_DIR}/x.txt)
eq_cli_test(eigs_nan 18 "line 3" eigs ${D}/nan.obj)
eq_cli_test(eigs_one_thread 0 "max residual" eigs ${D}/torus.obj --k 6 --threads 1)
eq_cli_test(eigs_bad_threads 105 "not in range" eigs ${D}/torus.obj --threads 3)
# Integers are decimal (CLI11 alone reads "010" as 8 and rejects "08").
eq_cli_test(eigs_k_leading_zero 0 "k = 10" eigs ${D}/torus.obj --k 010)
eq_cli_test(eigs_k_leading_zero_eight 0 "k = 8" eigs ${D}/torus.obj --k 08 --threads 01)
eq_cli_test(eigs_k_hex 105 "'0x10' is not a whole number" eigs ${D}/torus.obj --k 0x10)
eq_cli_test(remesh_d_sign_only 105 "'-' is not a whole number" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/x.obj --d=-)
eq_cli_test(complex_bad_threads 105 "not in range" complex ${D}/torus.obj --threads -1)
eq_cli_test(remesh_one_thread 0 "500 quads" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/torus_quads_1t.obj --target-quads 500 --threads 1)
eq_cli_test(complex_help 0 "--persistence" complex --help)
eq_cli_test(complex_help_cells 0 "--cells" complex --help)
eq_cli_test(complex_help_auto 0 "--auto" complex --help)
eq_cli_test(complex_persistence_above_one 25 "must lie in [0, 1], not 2" complex ${D}/torus.obj --field 5 --persistence 2)
eq_cli_test(complex_persistence_negative 25 "must lie in [0, 1], not -0.5" complex ${D}/torus.obj --field 5 --persistence -0.5)
eq_cli_test(complex_cells_negative 25 "--cells must be >= 0" complex ${D}/torus.obj --field 5 --cells -2)
eq_cli_test(complex_flags_exclusive 108 "excludes" complex ${D}/torus.obj --cells 4 --auto)
eq_cli_test(complex_torus_auto 0 "simplified (auto)" complex ${D}/torus.obj --field 5 --json ${CMAKE_CURRENT_BINARY_DIR}/torus_complex.json)
eq_cli_test(complex_torus_json 0 "\"simplified\": {" complex ${D}/torus.obj --field 5 --json - --quiet)
eq_cli_test(complex_torus_json_threshold 0 "\"smallest_remaining_persistence\":" complex ${D}/torus.obj --field 5 --json - --quiet)
eq_cli_test(complex_torus_persistence 0 "4 of 4 cancellations" complex ${D}/torus.obj --field 5 --persistence 1)
eq_cli_test(complex_torus_cells 0 "4 cells" complex ${D}/torus.obj --field 5 --cells 4)
eq_cli_test(complex_constant_field 25 "constant" complex ${D}/torus.obj --field 0)
eq_cli_test(remesh_help 0 "--sliver-ratio" remesh --help)
eq_cli_test(remesh_torus_target 0 "500 quads" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/torus_quads.obj --target-quads 500 --report ${CMAKE_CURRENT_BINARY_DIR}/torus_quads.json)
eq_cli_test(remesh_open_mesh 0 "1 boundary loop kept" remesh ${D}/disk.obj -o ${CMAKE_CURRENT_BINARY_DIR}/disk_quads.obj --target-quads 400)
eq_cli_test(remesh_non_manifold 23 "not manifold" remesh ${D}/bowtie.obj -o ${CMAKE_CURRENT_BINARY_DIR}/bowtie_quads.obj)
eq_cli_test(remesh_repeated_faces 0 "removed 1 duplicate faces and 1 faces with a repeated vertex" remesh ${D}/torus_repeats.obj -o ${CMAKE_CURRENT_BINARY_DIR}/repeats_quads.obj --target-quads 300)
eq_cli_test(remesh_two_components 0 "2 components (0 failed)" remesh ${D}/two_pieces.obj -o ${CMAKE_CURRENT_BINARY_DIR}/two_quads.obj --target-quads 800)
eq_cli_test(remesh_fit 0 "3 rounds, RMS normal residual" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/torus_fit.obj --target-quads 500 --fit 3)
eq_cli_test(remesh_last_field 0 "500 quads" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/torus_last_field.obj --target-quads 500 --last-field 20)
eq_cli_test(remesh_bad_last_field 25 "fields 4..3 are no range" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/x.obj --target-quads 500 --last-field 3)
eq_cli_test(remesh_last_field_needs_target 107 "--last-field requires --target-quads" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/x.obj --last-field 50)
eq_cli_test(remesh_bad_fit 105 "not in range" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/x.obj --fit 21)
eq_cli_test(remesh_bad_sliver_ratio 105 "not in range" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/x.obj --sliver-ratio 2)
eq_cli_test(remesh_bad_d 25 "--d must lie in [1, 256]" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/x.obj --d 0)
# Limits (issue 7): --max-vertices reaches every reader, --max-memory caps the address space.
eq_cli_test(max_vertices_help 0 "--max-memory" remesh --help)
eq_cli_test(max_vertices_obj 21 "line 12: the file has 24 vertices, more than the limit of 10; raise the limit with --max-vertices" info ${D}/torus.obj --max-vertices 10)
eq_cli_test(max_vertices_exact 0 "vertices              24" info ${D}/torus.obj --max-vertices 24)
eq_cli_test(max_vertices_eigs 21 "--max-vertices" eigs ${D}/torus.obj --max-vertices 23)
eq_cli_test(max_vertices_complex 21 "more than the limit of 23" complex ${D}/torus.obj --max-vertices 23)
eq_cli_test(max_vertices_convert 21 "more than the limit of 5" convert ${D}/disk.obj ${CMAKE_CURRENT_BINARY_DIR}/disk_out.ply --max-vertices 5)
eq_cli_test_no_output(max_vertices_remesh 21 "more than the limit of 5" ${CMAKE_CURRENT_BINARY_DIR}/limit_quads.obj
                      remesh ${D}/disk.obj -o ${CMAKE_CURRENT_BINARY_DIR}/limit_quads.obj --max-vertices 5)
eq_cli_test(max_vertices_zero 105 "--max-vertices" info ${D}/torus.obj --max-vertices 0)
if(NOT EIGENQUAD_SANITIZE)
  # An address-space limit cannot work under AddressSanitizer (its shadow memory is terabytes
  # of address space). The CLI's address space is ~75 MB before it reads anything.
  # A file of 100k vertices (800 KB): its read needs megabytes more than the heap has free once
  # the cap is set (limitAddressSpace returns the heap's free top to the system first; before
  # that, the tiny torus.obj used here read within the slack of some builds).
  string(REPEAT "v 0 0 0\n" 100000 eq_many_vertices)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/many_vertices.obj "${eq_many_vertices}f 1 2 3\n")
  eq_cli_test(max_memory_tiny_read 21 "out of memory (the --max-memory limit is 16 MB) while reading" eigs ${CMAKE_CURRENT_BINARY_DIR}/many_vertices.obj --k 6 --max-memory 16)
  # The read fits; refining the 24-vertex torus to 2M vertices does not.
  eq_cli_test_no_output(max_memory_remesh 21 "out of memory (the --max-memory limit is 200 MB) while remeshing" ${CMAKE_CURRENT_BINARY_DIR}/oom_quads.obj
                        remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/oom_quads.obj --min-vertices 2000000 --max-memory 200)
  eq_cli_test(max_memory_generous 0 "500 quads" remesh ${D}/torus.obj -o ${CMAKE_CURRENT_BINARY_DIR}/torus_quads_capped.obj --target-quads 500 --max-memory 2048)
endif()
