find_package(GTest REQUIRED)
include(GoogleTest)
# Test sources include their helpers as "support/...".
include_directories(${CMAKE_CURRENT_SOURCE_DIR})

# The calibration core's structure: its layering check and its link check, each shown to fail on an
# injected fault (cmake/LscalCheckLayers.cmake, cmake/LscalCoreIsPure.cmake).
add_test(NAME calib_structure_checks
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/layering
                 "-DLAYERS=${LSCAL_CALIB_LAYERS}" -P ${CMAKE_CURRENT_SOURCE_DIR}/calib/core/layering_test.cmake)
set_tests_properties(calib_structure_checks PROPERTIES LABELS "unit;core")

# Helpers shared by every test binary: run_command, rendered sessions, image poses, replay sessions.
add_library(lscal_test_support STATIC support/test_support.cc support/session_support.cc)
target_include_directories(lscal_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lscal_test_support PUBLIC lscal::calib GTest::gtest PRIVATE opencv_imgcodecs lscal::compile_options)

# The tests that need a private network namespace re-execute themselves in one (support/netns_main.cc)
# and skip where that is impossible.
add_library(lscal_netns_main OBJECT support/netns_main.cc)
target_link_libraries(lscal_netns_main PRIVATE GTest::gtest lscal::compile_options)

# calib/: the calibration core, one folder per layer (calib/include/lscal/calib/<layer>/), as a
# library: no hardware, no daemon, no command-line tool. Every layer's tests are labelled with it
# (ctest -L measure).
set(calib_test_layers core model measure estimate motion session simulate)
set(core_tests calib/core/file_io_test.cc)
set(model_tests calib/model/camera_model_test.cc calib/model/scan_model_test.cc calib/model/pattern_test.cc calib/model/pattern_print_test.cc)
set(measure_tests calib/measure/line_measurement_test.cc calib/measure/frame_measurement_test.cc
  calib/measure/frame_calibration_test.cc calib/measure/image_bad_input_test.cc)
set(estimate_tests calib/estimate/closed_form_test.cc calib/estimate/refinement_test.cc
  calib/estimate/uncertainty_test.cc calib/estimate/gradient_test.cc calib/estimate/bad_input_test.cc
  calib/estimate/view_rejection_test.cc calib/estimate/guidance_test.cc calib/estimate/verification_test.cc
  calib/estimate/variance_components_test.cc)
set(motion_tests calib/motion/motion_calibration_test.cc calib/motion/motion_outputs_test.cc)
set(session_tests calib/session/session_test.cc calib/session/rig_file_test.cc calib/session/result_io_test.cc
  calib/session/report_test.cc calib/session/session_doc_test.cc calib/session/serialization_test.cc
  calib/session/fuzz_regression_test.cc calib/session/scan_record_test.cc)
set(simulate_tests calib/simulate/render_test.cc calib/simulate/render_scan_test.cc calib/simulate/scan_corner_test.cc calib/simulate/pattern_scan_test.cc calib/simulate/rectification_test.cc calib/simulate/end_to_end_test.cc calib/simulate/corpus_test.cc)
add_custom_target(lscal_calib_tests)
foreach(layer IN LISTS calib_test_layers)
  add_executable(lscal_${layer}_tests ${${layer}_tests})
  target_link_libraries(lscal_${layer}_tests PRIVATE lscal_test_support GTest::gtest_main opencv_imgcodecs
    opencv_imgproc yaml-cpp lscal::compile_options)
  target_compile_definitions(lscal_${layer}_tests PRIVATE LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Two labels as LABELS twice: gtest_discover_tests splits a list value ("unit;model" gave the
  # label unit and a stray property "model"), and ctest appends repeated LABELS.
  gtest_discover_tests(lscal_${layer}_tests PROPERTIES LABELS unit LABELS ${layer} DISCOVERY_TIMEOUT 60)
  add_dependencies(lscal_calib_tests lscal_${layer}_tests)
endforeach()
# The durable write's tests swap the system calls behind it (calib/src/core/file_syscalls.h).
target_include_directories(lscal_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/calib/src)
# So do the scan record's full-disk tests.
target_include_directories(lscal_session_tests PRIVATE ${PROJECT_SOURCE_DIR}/calib/src)

# The `lscal` command-line tool as a user runs it: exit codes, messages, files written.
add_executable(lscal_cli_tests cli/cli_usage_test.cc cli/calibrate_command_test.cc cli/calibrate_frame_command_test.cc
  cli/verify_command_test.cc cli/scan_commands_test.cc
  cli/corrupt_session_test.cc cli/replay_test.cc cli/corpus_sessions_test.cc support/replay_sessions.cc)
target_link_libraries(lscal_cli_tests PRIVATE lscal_test_support GTest::gtest_main opencv_imgcodecs opencv_imgproc
  yaml-cpp lscal::compile_options)
target_compile_definitions(lscal_cli_tests PRIVATE LSCAL_CLI_PATH="$<TARGET_FILE:lscal>"
  LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(lscal_cli_tests lscal)
gtest_discover_tests(lscal_cli_tests PROPERTIES LABELS unit LABELS cli DISCOVERY_TIMEOUT 60)

# Replay sessions (tests/data/sessions/), rendered by the project's renderer: the generator that
# regenerates them (lscal_make_replay_sessions DIR); tests/cli/replay_test.cc calibrates each.
add_executable(lscal_make_replay_sessions support/make_replay_sessions.cc support/replay_sessions.cc)
target_link_libraries(lscal_make_replay_sessions PRIVATE lscal_test_support yaml-cpp lscal::compile_options)

# acquire/: device interfaces, simulated/replay/in-memory backends, stereo pairing.
add_executable(lscal_acquire_tests
  acquire/calib_renderer_rig_test.cc
  acquire/capture_recorder_test.cc
  acquire/scan_recorder_test.cc
  acquire/replay_session_test.cc
  acquire/config_test.cc
  acquire/device_state_test.cc
  acquire/gpio_test.cc
  acquire/sim_camera_test.cc
  acquire/stereo_capture_test.cc
)
target_link_libraries(lscal_acquire_tests PRIVATE lscal::acquire opencv_imgcodecs GTest::gtest_main lscal::compile_options)
target_compile_definitions(lscal_acquire_tests PRIVATE LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # tests/data/sessions
target_include_directories(lscal_acquire_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # support/limits_support.h
# The scan recorder's full-disk test swaps the system calls behind the durable write.
target_include_directories(lscal_acquire_tests PRIVATE ${PROJECT_SOURCE_DIR}/calib/src)
if(LSCAL_WITH_ARAVIS)
  target_compile_definitions(lscal_acquire_tests PRIVATE LSCAL_WITH_ARAVIS)
endif()
gtest_discover_tests(lscal_acquire_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The Aravis backend against Aravis's in-process fake GigE camera; the binary re-executes itself
# in a private network namespace (unshare -n) and skips where that is impossible.
if(LSCAL_WITH_ARAVIS)
  add_executable(lscal_aravis_tests acquire/aravis_test.cc acquire/aravis_line_start_test.cc acquire/simulated_gige_camera_test.cc
    $<TARGET_OBJECTS:lscal_netns_main>)
  target_link_libraries(lscal_aravis_tests PRIVATE lscal::acquire PkgConfig::ARAVIS GTest::gtest lscal::compile_options)
  gtest_discover_tests(lscal_aravis_tests PROPERTIES LABELS integration DISCOVERY_TIMEOUT 60)
endif()

# V4L2 (vivid) + GPIO (gpio-sim) against the real kernel drivers in a qemu guest (tests/vm).
# Only in unsanitized builds: the guest run costs about a minute of CI time.
if(LSCAL_WITH_V4L2 AND LSCAL_WITH_GPIOD)
  add_executable(lscal_vm_tests vm/vm_devices_test.cc vm/lscald_button_test.cc)
  target_link_libraries(lscal_vm_tests PRIVATE lscal::acquire lscal::daemon GTest::gtest_main lscal::compile_options)
  target_include_directories(lscal_vm_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # acquire/line_index_renderer.h
  # lscald in the guest, on gpio-sim lines (tests/vm/lscald-gpio.yaml).
  target_compile_definitions(lscal_vm_tests PRIVATE LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LSCALD_PATH="$<TARGET_FILE:lscald>")
  add_dependencies(lscal_vm_tests lscald)
  if(NOT LSCAL_SANITIZE)
    add_test(NAME vm_v4l2_gpio_guest
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm/run_vm_tests.sh $<TARGET_FILE:lscal_vm_tests>
                     ${CMAKE_CURRENT_BINARY_DIR}/vm-work)
    # RUN_SERIAL: the TCG guest takes both cores; timing-sensitive tests should not share them.
    set_tests_properties(vm_v4l2_gpio_guest PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
  endif()
endif()

# firmware_host/: lscald and lscalctl (issue 6). Unit tests of the daemon's parts, then the daemon
# as a process; the simulated rig uses no network (in-memory GPIO, simulated cameras).
add_executable(lscal_daemon_tests
  daemon/state_machine_test.cc
  daemon/protocol_test.cc
  daemon/config_test.cc
  daemon/control_server_test.cc
  daemon/scan_replay_test.cc
)
if(LSCAL_WITH_WEB)
  target_sources(lscal_daemon_tests PRIVATE daemon/web_api_test.cc)
endif()
target_link_libraries(lscal_daemon_tests PRIVATE lscal::daemon lscal_test_support yaml-cpp GTest::gtest_main lscal::compile_options)
target_compile_definitions(lscal_daemon_tests PRIVATE LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(lscal_daemon_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # support/limits_support.h
gtest_discover_tests(lscal_daemon_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# In a private network namespace (netns_main.cc): the shipped config's line camera is Aravis on
# the fake GigE camera.
add_executable(lscal_daemon_integration_tests daemon/watchdog_test.cc daemon/lscald_test.cc daemon/lscald_scan_test.cc daemon/fault_test.cc
  daemon/security_test.cc $<TARGET_OBJECTS:lscal_netns_main>)
target_link_libraries(lscal_daemon_integration_tests PRIVATE lscal::daemon yaml-cpp GTest::gtest lscal::compile_options)
if(LSCAL_WITH_WEB)
  # The web console over real sockets; its client parses the responses with Beast.
  target_sources(lscal_daemon_integration_tests PRIVATE daemon/web_console_test.cc)
  target_link_libraries(lscal_daemon_integration_tests PRIVATE Boost::headers)
endif()
target_compile_definitions(lscal_daemon_integration_tests PRIVATE LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LSCALD_PATH="$<TARGET_FILE:lscald>" LSCALCTL_PATH="$<TARGET_FILE:lscalctl>" LSCAL_PATH="$<TARGET_FILE:lscal>")
add_dependencies(lscal_daemon_integration_tests lscald lscalctl lscal)
# FaultInjection.KillNine...: 20 kill -9s in CI (~35 s), 10 under the sanitizers (which run the
# same code paths several times slower); the 100 of docs/reliability.md are bench/kill9_bench.sh.
# A fresh clone has no ctest timing history: COST makes this longest test start first rather than
# end alone on one core.
set(kill_iterations 20)
if(LSCAL_SANITIZE)
  set(kill_iterations 10)
endif()
gtest_discover_tests(lscal_daemon_integration_tests TEST_FILTER "-FaultInjection.KillNine*"
  PROPERTIES LABELS integration TIMEOUT 600 DISCOVERY_TIMEOUT 60)
gtest_discover_tests(lscal_daemon_integration_tests TEST_FILTER "FaultInjection.KillNine*"
  PROPERTIES LABELS integration TIMEOUT 600 COST 1000 ENVIRONMENT LSCAL_KILL_ITERATIONS=${kill_iterations}
  DISCOVERY_TIMEOUT 60)

# The web console in headless Chromium (Selenium + chromedriver, all from Debian), against lscald on
# the simulated rig in a private network namespace; screenshots and the event-to-page latency in
# web-browser/. Debian's python3 (/usr/bin), which has python3-selenium; skips (77) without them.
if(LSCAL_WITH_WEB)
  set(lscal_aravis_flag OFF)
  if(LSCAL_WITH_ARAVIS)
    set(lscal_aravis_flag ON)
  endif()
  add_test(NAME web_console_browser
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/daemon/web_browser_test.py $<TARGET_FILE:lscald>
                   $<TARGET_FILE:lscalctl> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/web-browser ${lscal_aravis_flag})
  set_tests_properties(web_console_browser PROPERTIES LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# The line camera lost mid-session: lscald in-process with the Aravis backend on acquire's simulated
# GigE camera (unplug/replug), in a private network namespace like the Aravis tests.
if(LSCAL_WITH_ARAVIS)
  add_executable(lscal_daemon_gige_tests daemon/gige_fault_test.cc $<TARGET_OBJECTS:lscal_netns_main>)
  target_link_libraries(lscal_daemon_gige_tests PRIVATE lscal::daemon yaml-cpp GTest::gtest lscal::compile_options)
  target_compile_definitions(lscal_daemon_gige_tests PRIVATE LSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(lscal_daemon_gige_tests PROPERTIES LABELS integration TIMEOUT 300 DISCOVERY_TIMEOUT 60)
endif()

# The unit file: systemd-analyze verify passes and the offline security exposure is <= 1.5
# (measured 1.4; docs/reliability.md lists what is left and why).
add_test(NAME systemd_unit COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/daemon/check_unit.sh
  ${PROJECT_SOURCE_DIR}/systemd/lscald.service $<TARGET_FILE:lscald> 1.5 ${PROJECT_SOURCE_DIR}/systemd/lscald-web.socket)
set_tests_properties(systemd_unit PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
