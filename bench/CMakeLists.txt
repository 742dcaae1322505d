find_package(benchmark REQUIRED)
add_executable(bench_step bench_step.cc)
target_link_libraries(bench_step PRIVATE tiltsitter::core benchmark::benchmark PkgConfig::BULLET)
