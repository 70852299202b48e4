# libFuzzer target (clang only; configure with the "fuzz" preset, run with `make fuzz`).
# The preset compiles everything with -fsanitize=fuzzer-no-link,address,undefined; only this
# executable links libFuzzer's driver (-fsanitize=fuzzer). RelWithDebInfo there uses
# -gline-tables-only (file:line in sanitizer stacks, ~20% faster to compile than -g).
add_executable(fuzz_readers fuzz_readers.cpp)
target_link_libraries(fuzz_readers PRIVATE eigenquad_core)
target_compile_options(fuzz_readers PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_readers PRIVATE -fsanitize=fuzzer,address,undefined)
