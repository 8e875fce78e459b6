# Benchmarks (Google Benchmark). Each prints the figures it measures; none is a pass/fail test.
find_package(benchmark REQUIRED)
