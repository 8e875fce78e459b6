# The `lscal` command-line tool: thin subcommands over the calibration core.
add_executable(lscal
  main.cc
  args.cc
  simulate_command.cc
  pattern_command.cc
  render_command.cc
  measure_command.cc
  calibrate_frame_command.cc
  svg_plot.cc
)
target_include_directories(lscal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lscal PRIVATE lscal::calib lscal::compile_options)
install(TARGETS lscal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# `lscal calibrate` (issue 4). Image measurement comes from the pixels work; until it is in the
# tree the command calibrates only sessions whose detections are cached. Remove the fallback once
# calib/src/frame_measurement.cc and line_measurement.cc are merged.
target_sources(lscal PRIVATE calibrate_command.cc)
if(EXISTS ${PROJECT_SOURCE_DIR}/calib/src/frame_measurement.cc AND EXISTS ${PROJECT_SOURCE_DIR}/calib/src/line_measurement.cc)
  target_sources(lscal PRIVATE pose_measurement.cc)
else()
  target_sources(lscal PRIVATE pose_measurement_pending.cc)
endif()
