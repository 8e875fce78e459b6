# Benchmarks (Google Benchmark): speed targets and long accuracy runs that print their figures,
# never asserted by timed tests.
find_package(benchmark REQUIRED)

add_executable(lscal_measurement_bench measurement_bench.cc)
target_include_directories(lscal_measurement_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(lscal_measurement_bench PRIVATE lscal::calib opencv_imgproc benchmark::benchmark lscal::compile_options)

add_executable(lscal_calib_bench calib_bench.cc)
target_link_libraries(lscal_calib_bench PRIVATE lscal::calib benchmark::benchmark lscal::compile_options)

add_executable(lscal_guidance_bench guidance_bench.cc)
target_link_libraries(lscal_guidance_bench PRIVATE lscal::calib benchmark::benchmark lscal::compile_options)

# acquire/: Aravis throughput vs arv-camera-test-0.8, trigger-to-pair latency
# (run through bench/run_acquire_bench.sh: it needs a private network namespace).
if(LSCAL_WITH_ARAVIS)
  add_executable(lscal_acquire_bench acquire_bench.cc)
  target_link_libraries(lscal_acquire_bench PRIVATE lscal::acquire benchmark::benchmark lscal::compile_options)
endif()

# Scan acquisition on the simulated rig: a long scan to disk, lines/s, losses by cause, memory, CPU.
add_executable(lscal_scan_record_bench scan_record_bench.cc)
target_link_libraries(lscal_scan_record_bench PRIVATE lscal::acquire lscal::compile_options)

# Soak: >= 10,000 trigger -> pair -> measure cycles on the simulated rig as lscald builds it;
# prints lost / mispaired pairs, resident memory and file descriptors (docs/reliability.md).
add_executable(lscal_soak_bench soak_bench.cc)
target_link_libraries(lscal_soak_bench PRIVATE lscal::daemon lscal::compile_options)

# The corpus study (docs/method.md, "Images lscal did not render"): random sessions of images made
# by the independent image-formation path, calibrated by the lscal command, compared with the truth.
add_executable(lscal_corpus_bench corpus_bench.cc)
target_link_libraries(lscal_corpus_bench PRIVATE lscal::calib lscal::compile_options)
target_compile_definitions(lscal_corpus_bench PRIVATE LSCAL_CLI_PATH="$<TARGET_FILE:lscal>")
add_dependencies(lscal_corpus_bench lscal)

# The web console's cost: capture latency with 20 read-only web clients vs none (through
# bench/run_web_bench.sh: a private network namespace and a scratch state directory).
if(LSCAL_WITH_WEB)
  add_executable(lscal_web_bench web_console_bench.cc)
  target_include_directories(lscal_web_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(lscal_web_bench PRIVATE lscal::daemon Boost::headers lscal::compile_options)
  add_dependencies(lscal_web_bench lscald)
endif()

# Scans of moving targets (issue 13): rectification speed (2048 x 4000 scan) and the rendered
# motion experiment (50 trials of 2048 x 2400 scans with 12 triggers).
add_executable(lscal_scan_bench scan_bench.cc)
target_link_libraries(lscal_scan_bench PRIVATE lscal::calib opencv_core lscal::compile_options)

# Motion calibration (issue 13): the joint estimate from a 4000-line scan with 20 triggers.
add_executable(lscal_motion_bench motion_bench.cc)
target_include_directories(lscal_motion_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(lscal_motion_bench PRIVATE lscal::calib opencv_core benchmark::benchmark lscal::compile_options)

# verify's clean-rig alarms by treatment of the stored noise (docs/method.md, "Verification").
add_executable(lscal_verification_bench verification_bench.cc)
target_link_libraries(lscal_verification_bench PRIVATE lscal::calib lscal::compile_options)
