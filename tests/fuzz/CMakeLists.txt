# libFuzzer targets, one per reader (LSCAL_FUZZ=ON, clang). Seed corpora in corpus/<target>/,
# dictionaries in dict/; run_fuzzers.sh builds and runs them (docs/reliability.md, "Fuzzing").
#
# The readers are compiled here from their own sources rather than by linking lscal::calib: the
# whole calibration core (Ceres templates) takes ~20 min to build instrumented on 2 cores, the
# readers a minute or two, and the fuzzers need nothing else.
find_package(Boost 1.74 REQUIRED)  # Beast: the web console's HTTP reader (fuzz_web_request)
set(calib_src ${PROJECT_SOURCE_DIR}/calib/src)
set(daemon_src ${PROJECT_SOURCE_DIR}/firmware_host/daemon/src)
add_library(lscal_fuzz_readers STATIC
  ${calib_src}/core/expected.cc
  ${calib_src}/core/file_io.cc
  ${calib_src}/core/json_fields.cc
  ${calib_src}/core/yaml_fields.cc
  ${calib_src}/core/rigid.cc
  ${calib_src}/core/singular_vectors.cc
  ${calib_src}/model/frame_camera.cc
  ${calib_src}/model/line_camera.cc
  ${calib_src}/model/pattern.cc
  ${calib_src}/model/scan_model.cc
  ${calib_src}/model/calibration_targets.cc
  ${calib_src}/estimate/rig_parameters.cc
  ${calib_src}/estimate/view_plane_accuracy.cc
  ${calib_src}/session/covariance_yaml.cc
  ${calib_src}/session/rig_file.cc
  ${calib_src}/session/session_format.cc
  ${calib_src}/session/session_reader.cc
  ${calib_src}/session/scan_directory.cc
  ${calib_src}/measure/image_io.cc
  ${daemon_src}/protocol.cc
  ${daemon_src}/state_machine.cc
  ${daemon_src}/http_codec.cc
  ${daemon_src}/web_api.cc
)
target_include_directories(lscal_fuzz_readers
  PUBLIC ${PROJECT_SOURCE_DIR}/calib/include ${PROJECT_SOURCE_DIR}/firmware_host/daemon/include
         ${PROJECT_SOURCE_DIR}/acquire/include ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${calib_src})
target_link_libraries(lscal_fuzz_readers
  PUBLIC Eigen3::Eigen Ceres::ceres nlohmann_json::nlohmann_json opencv_core Boost::headers
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_aruco yaml-cpp lscal::compile_options)
target_compile_definitions(lscal_fuzz_readers PUBLIC _USE_MATH_DEFINES)

set(targets fuzz_pattern_yaml fuzz_rig_yaml fuzz_session_manifest fuzz_session_journal fuzz_image
            fuzz_control_protocol fuzz_web_request)
foreach(name IN LISTS targets)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE lscal_fuzz_readers lscal::compile_options)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(lscal_fuzzers DEPENDS ${targets})
