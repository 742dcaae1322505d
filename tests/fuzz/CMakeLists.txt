# libFuzzer harnesses (TILTSITTER_FUZZ=ON, clang only). scripts/fuzz.sh builds and runs them;
# the seed corpora live in corpus/<harness>/.
add_executable(fuzz_toml fuzz_toml.cc)
target_link_libraries(fuzz_toml PRIVATE tiltsitter::core)
target_link_options(fuzz_toml PRIVATE -fsanitize=fuzzer)
