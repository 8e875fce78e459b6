find_package(GTest REQUIRED)
include(GoogleTest)

add_library(lscal_test_support STATIC support/test_support.cc)
target_include_directories(lscal_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lscal_test_support PUBLIC lscal::calib GTest::gtest PRIVATE lscal::compile_options)

add_executable(lscal_calib_tests
  calib/camera_model_test.cc
  calib/pattern_test.cc
  calib/closed_form_test.cc
  calib/refinement_test.cc
  calib/uncertainty_test.cc
  calib/gradient_test.cc
  calib/bad_input_test.cc
  calib/serialization_test.cc
)
target_link_libraries(lscal_calib_tests PRIVATE lscal_test_support GTest::gtest_main lscal::compile_options)
gtest_discover_tests(lscal_calib_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# acquire/: device interfaces, simulated/replay/in-memory backends, stereo pairing.
add_executable(lscal_acquire_tests
  acquire/config_test.cc
  acquire/device_state_test.cc
  acquire/gpio_test.cc
  acquire/sim_camera_test.cc
  acquire/stereo_capture_test.cc
)
target_link_libraries(lscal_acquire_tests PRIVATE lscal::acquire opencv_imgcodecs GTest::gtest_main lscal::compile_options)
if(LSCAL_WITH_ARAVIS)
  target_compile_definitions(lscal_acquire_tests PRIVATE LSCAL_WITH_ARAVIS)
endif()
gtest_discover_tests(lscal_acquire_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
