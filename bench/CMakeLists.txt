# Benchmarks (Google Benchmark): speed figures live here, not in timed unit tests.
find_package(benchmark REQUIRED)
