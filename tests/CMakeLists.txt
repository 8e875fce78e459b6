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

# Image measurement (issue 3): rendered images against their ground truth; a few seconds each.
add_executable(lscal_image_tests
  calib/line_measurement_test.cc
  calib/end_to_end_test.cc
  calib/frame_measurement_test.cc
  calib/render_test.cc
  calib/frame_calibration_test.cc
  calib/pattern_print_test.cc
  calib/image_bad_input_test.cc
)
target_link_libraries(lscal_image_tests PRIVATE lscal_test_support GTest::gtest_main opencv_imgproc opencv_imgcodecs lscal::compile_options)
gtest_discover_tests(lscal_image_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
