# lscal_calib: the calibration core. A pure library: Eigen, Ceres, OpenCV (core, imgproc, calib3d,
# imgcodecs; aruco from Debian's libopencv-contrib-dev for ChArUco boards) and the YAML/JSON readers;
# nothing of hardware, daemons or systemd (checked below and in cmake/LscalCoreIsPure.cmake).
#
# One source list per layer folder, in dependency order: a layer includes only the layers listed
# before it (docs/architecture.md; checked by cmake/LscalCheckLayers.cmake on every build).
set(LSCAL_CALIB_LAYERS core model measure estimate motion session simulate CACHE INTERNAL
    "calib/ layers, lowest first")

set(core_sources
  src/core/expected.cc
  src/core/file_io.cc
  src/core/json_fields.cc
  src/core/rigid.cc
  src/core/yaml_fields.cc
)
set(model_sources
  src/model/frame_camera.cc
  src/model/line_camera.cc
  src/model/scan_model.cc
  src/model/observations.cc
  src/model/pattern.cc
  src/model/pattern_print.cc
  src/model/calibration_targets.cc
)
set(measure_sources
  src/measure/frame_calibration.cc
  src/measure/frame_measurement.cc
  src/measure/image_io.cc
  src/measure/line_measurement.cc
  src/measure/pose_estimation.cc
  src/measure/scan_measurement.cc
)
set(estimate_sources
  src/estimate/calibrate.cc
  src/estimate/calibration_diff.cc
  src/estimate/calibration_problem.cc
  src/estimate/calibration_result.cc
  src/estimate/closed_form.cc
  src/estimate/correspondences.cc
  src/estimate/guidance.cc
  src/estimate/mle_refinement.cc
  src/estimate/model_selection.cc
  src/estimate/nelder_mead.cc
  src/estimate/paper_refinement.cc
  src/estimate/rig_parameters.cc
  src/estimate/uncertainty.cc
  src/estimate/variance_components.cc
  src/estimate/verification.cc
  src/estimate/view_plane_accuracy.cc
  src/estimate/view_rejection.cc
)
set(motion_sources
  src/motion/closed_form_motion.cc
  src/motion/motion_calibration.cc
  src/motion/motion_outputs.cc
  src/motion/motion_problem.cc
  src/motion/rectification.cc
)
set(session_sources
  src/session/covariance_yaml.cc
  src/session/pose_measurement.cc
  src/session/report.cc
  src/session/result_io.cc
  src/session/rig_file.cc
  src/session/scan_directory.cc
  src/session/scan_writer.cc
  src/session/scan_measurement_io.cc
  src/session/scan_motion.cc
  src/session/scan_plane.cc
  src/session/serialization.cc
  src/session/session_format.cc
  src/session/session_reader.cc
  src/session/session_writer.cc
  src/session/verification_io.cc
  src/session/detection_cache.cc
)
set(simulate_sources
  src/simulate/corpus.cc
  src/simulate/corpus_render.cc
  src/simulate/experiments.cc
  src/simulate/render.cc
  src/simulate/render_scan.cc
  src/simulate/scan_experiment.cc
  src/simulate/rendered_observations.cc
  src/simulate/scan_features.cc
  src/simulate/motion_experiment.cc
  src/simulate/simulation.cc
  src/simulate/verification_experiment.cc
)

add_library(lscal_calib
  ${core_sources} ${model_sources} ${measure_sources} ${estimate_sources} ${motion_sources} ${session_sources}
  ${simulate_sources})
add_library(lscal::calib ALIAS lscal_calib)
target_include_directories(lscal_calib PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
# PUBLIC: the headers expose Eigen types, Ceres options, nlohmann::json and cv::Mat.
target_link_libraries(lscal_calib
  PUBLIC Eigen3::Eigen Ceres::ceres nlohmann_json::nlohmann_json opencv_core
  PRIVATE opencv_imgproc opencv_calib3d opencv_imgcodecs opencv_aruco yaml-cpp lscal::compile_options)
target_compile_definitions(lscal_calib PUBLIC _USE_MATH_DEFINES)
set_property(SOURCE src/session/session_format.cc APPEND PROPERTY COMPILE_DEFINITIONS
             LSCAL_SOFTWARE_VERSION="${PROJECT_VERSION}")

# The layering, checked on every build: the stamp depends on every calib/ source and header, so an
# edit that adds an upward include fails the next build (tests/core/layering_test.cmake shows it).
file(GLOB_RECURSE calib_layered_files CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/include/lscal/calib/*.h ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h
  ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/layering.stamp
  COMMAND ${CMAKE_COMMAND} -DCALIB_DIR=${CMAKE_CURRENT_SOURCE_DIR} "-DLAYERS=${LSCAL_CALIB_LAYERS}"
          -P ${PROJECT_SOURCE_DIR}/cmake/LscalCheckLayers.cmake
  COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_CURRENT_BINARY_DIR}/layering.stamp
  DEPENDS ${calib_layered_files} ${PROJECT_SOURCE_DIR}/cmake/LscalCheckLayers.cmake
  COMMENT "Checking calib/ layering (a layer includes only lower ones)"
  VERBATIM)
add_custom_target(lscal_calib_layering ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/layering.stamp)
add_dependencies(lscal_calib lscal_calib_layering)

add_subdirectory(cli)
