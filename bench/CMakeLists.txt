find_package(benchmark REQUIRED)
add_executable(bench_step bench_step.cc)
target_link_libraries(bench_step PRIVATE tiltsitter::core benchmark::benchmark PkgConfig::BULLET)
add_executable(bench_flight bench_flight.cc)
target_link_libraries(bench_flight PRIVATE tiltsitter::core benchmark::benchmark)
# The replaced operator new/delete pair (allocation counting) trips a GCC false positive.
target_compile_options(bench_flight PRIVATE -Wno-mismatched-new-delete)
