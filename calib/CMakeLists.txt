# lscal_calib: the calibration core. A pure library: Eigen, Ceres, OpenCV (core, calib3d; aruco
# from Debian's libopencv-contrib-dev for ChArUco boards) and YAML/JSON readers only; nothing of
# hardware, daemons or systemd.
add_library(lscal_calib
  src/calibrate.cc
  src/calibration_problem.cc
  src/calibration_result.cc
  src/closed_form.cc
  src/correspondences.cc
  src/expected.cc
  src/experiments.cc
  src/frame_camera.cc
  src/line_camera.cc
  src/mle_refinement.cc
  src/model_selection.cc
  src/nelder_mead.cc
  src/observations.cc
  src/paper_refinement.cc
  src/pattern.cc
  src/pose_estimation.cc
  src/rigid.cc
  src/serialization.cc
  src/simulation.cc
  src/uncertainty.cc
  src/yaml_fields.cc
  # image measurement (issue 3)
  src/frame_calibration.cc
  src/frame_measurement.cc
  src/image_io.cc
  src/line_measurement.cc
  src/pattern_print.cc
  src/render.cc
)
add_library(lscal::calib ALIAS lscal_calib)
target_include_directories(lscal_calib PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_link_libraries(lscal_calib
  PUBLIC Eigen3::Eigen Ceres::ceres nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_calib3d yaml-cpp lscal::compile_options)
# The image-measurement headers expose cv::Mat.
target_link_libraries(lscal_calib PUBLIC opencv_core PRIVATE opencv_imgproc opencv_imgcodecs)
target_compile_definitions(lscal_calib PUBLIC _USE_MATH_DEFINES)

add_subdirectory(cli)

# Sessions, rig files, results, report and guidance (docs/session-format.md). Kept as a separate
# block so that the source list above stays untouched by this work.
target_sources(lscal_calib PRIVATE
  src/session.cc
  src/rig_file.cc
  src/view_rejection.cc
  src/guidance.cc
  src/result_io.cc
  src/report.cc
  src/pose_measurement.cc
)
target_link_libraries(lscal_calib PUBLIC opencv_core PRIVATE opencv_imgcodecs)
# ChArUco boards (calibrate-frame, the renderer): OpenCV contrib's aruco module, required (a
# Debian 12 package, libopencv-contrib-dev, which libopencv-dev already depends on).
target_link_libraries(lscal_calib PRIVATE opencv_aruco)
set_property(SOURCE src/session.cc APPEND PROPERTY COMPILE_DEFINITIONS LSCAL_SOFTWARE_VERSION="${PROJECT_VERSION}")
