# libFuzzer harnesses (TILTSITTER_FUZZ=ON, clang only). scripts/fuzz.sh builds and runs them;
# the seed corpora live in corpus/<corpus>/ (fuzz_toml: toml, fuzz_airframe_xml: airframe_xml,
# fuzz_sweep: sweep, fuzz_calibration: calibration).
add_executable(fuzz_toml fuzz_toml.cc)
target_link_libraries(fuzz_toml PRIVATE tiltsitter::core)
target_link_options(fuzz_toml PRIVATE -fsanitize=fuzzer)

# The sweep-file reader of `tiltsitter tune`.
add_executable(fuzz_sweep fuzz_sweep.cc)
target_link_libraries(fuzz_sweep PRIVATE tiltsitter::optim)
target_link_options(fuzz_sweep PRIVATE -fsanitize=fuzzer)

# The calibration targets reader of `tiltsitter calibrate` and the cost at its start.
add_executable(fuzz_calibration fuzz_calibration.cc)
target_link_libraries(fuzz_calibration PRIVATE tiltsitter::optim)
target_link_options(fuzz_calibration PRIVATE -fsanitize=fuzzer)

# The airframe importer and merge; the harness reads the merged tree itself with pugixml.
find_package(pugixml REQUIRED)
add_executable(fuzz_airframe_xml fuzz_airframe_xml.cc)
target_link_libraries(fuzz_airframe_xml PRIVATE tiltsitter::optim pugixml::pugixml)
target_link_options(fuzz_airframe_xml PRIVATE -fsanitize=fuzzer)
