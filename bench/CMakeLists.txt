# Benchmarks (Google Benchmark). Each prints the figures it measures; none is a pass/fail test.
find_package(benchmark REQUIRED)

add_executable(lscal_guidance_bench guidance_bench.cc)
target_link_libraries(lscal_guidance_bench PRIVATE lscal::calib benchmark::benchmark lscal::compile_options)
