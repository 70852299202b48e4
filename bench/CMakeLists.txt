# Benchmarks print JSON and never pass or fail on time. Run: build/native/bench/eq_bench_io [files...]
add_executable(eq_bench_io bench_io.cpp)
target_link_libraries(eq_bench_io PRIVATE eigenquad_core)
add_executable(eq_bench_eigs bench_eigs.cpp)
target_link_libraries(eq_bench_eigs PRIVATE eigenquad_core)
add_executable(eq_bench_complex bench_complex.cpp)
target_link_libraries(eq_bench_complex PRIVATE eigenquad_core)
add_executable(eq_bench_remesh bench_remesh.cpp)
target_link_libraries(eq_bench_remesh PRIVATE eigenquad_core)
