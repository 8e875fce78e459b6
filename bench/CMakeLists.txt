# Benchmarks: speed and accuracy targets are measured here and printed, never asserted by timed tests.
find_package(benchmark REQUIRED)

add_executable(lscal_calib_bench calib_bench.cc)
target_link_libraries(lscal_calib_bench PRIVATE lscal::calib benchmark::benchmark lscal::compile_options)

add_executable(lscal_guidance_bench guidance_bench.cc)
target_link_libraries(lscal_guidance_bench PRIVATE lscal::calib benchmark::benchmark lscal::compile_options)

add_executable(lscal_measurement_bench measurement_bench.cc)
target_link_libraries(lscal_measurement_bench PRIVATE lscal::calib opencv_imgproc benchmark::benchmark lscal::compile_options)
