# Benchmarks (Google Benchmark): speed figures live here, not in timed unit tests.
find_package(benchmark REQUIRED)

# acquire/: Aravis throughput vs arv-camera-test-0.8, trigger-to-pair latency
# (run through bench/run_acquire_bench.sh: it needs a private network namespace).
if(LSCAL_WITH_ARAVIS)
  add_executable(lscal_acquire_bench acquire_bench.cc)
  target_link_libraries(lscal_acquire_bench PRIVATE lscal::acquire benchmark::benchmark lscal::compile_options)
endif()
