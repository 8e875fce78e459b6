# Benchmarks (Google Benchmark): speed targets and long accuracy runs that print their figures.
find_package(benchmark REQUIRED)

add_executable(lscal_measurement_bench measurement_bench.cc)
target_include_directories(lscal_measurement_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(lscal_measurement_bench PRIVATE lscal::calib opencv_imgproc benchmark::benchmark lscal::compile_options)
