# lscal_acquire: device interfaces (include/lscal/acquire/), the factory that picks a backend from
# the rig configuration, stereo capture, and the backends (src/<backend>/, private: nothing
# outside acquire/ includes a backend header). Simulated, replay and in-memory backends are always
# built; the hardware ones are behind LSCAL_WITH_ARAVIS / LSCAL_WITH_V4L2 / LSCAL_WITH_GPIOD.
add_library(lscal_acquire
  src/button_input.cc
  src/calib_scene_renderer.cc
  src/scan_scene_renderer.cc
  src/simulated_conveyor.cc
  src/line_timeline.cc
  src/scan_recorder.cc
  src/camera_device.cc
  src/capture_recorder.cc
  src/capture.cc
  src/device_state.cc
  src/factory.cc
  src/frame_camera_device.cc
  src/gpio_device.cc
  src/gpio_line.cc
  src/in_memory_gpio.cc
  src/line_scan_camera_device.cc
  src/image_pool.cc
  src/replay.cc
  src/scan_replay.cc
  src/scene_renderer.cc
  src/settings.cc
  src/status_led.cc
  src/stereo_capture.cc
  src/trigger_output.cc
  src/sim/sim_cameras.cc
  src/aravis/simulated_gige_camera.cc  # builds without Aravis too (start() then says how to enable it)
)
add_library(lscal::acquire ALIAS lscal_acquire)
target_include_directories(lscal_acquire PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
find_package(Threads REQUIRED)
target_link_libraries(lscal_acquire
  PUBLIC lscal::calib opencv_core Threads::Threads
  PRIVATE opencv_imgcodecs opencv_imgproc yaml-cpp lscal::compile_options)

if(LSCAL_WITH_ARAVIS OR LSCAL_WITH_GPIOD)
  find_package(PkgConfig REQUIRED)
endif()
if(LSCAL_WITH_ARAVIS)
  # aravis-0.8.pc lists libusb-1.0 in Requires.private: Debian needs libusb-1.0-0-dev for it.
  pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET GLOBAL aravis-0.8)  # GLOBAL: the tests use it too
  target_sources(lscal_acquire PRIVATE src/aravis/aravis_line_scan_camera.cc)
  target_link_libraries(lscal_acquire PRIVATE PkgConfig::ARAVIS)
  target_compile_definitions(lscal_acquire PRIVATE LSCAL_WITH_ARAVIS)
  # The simulated GigE camera's GenICam file: installed beside lscald's other data, found there
  # or (a build tree) in the source tree (simulated_gige_genicam_file()).
  target_compile_definitions(lscal_acquire PRIVATE LSCAL_GENICAM_DIR="${CMAKE_INSTALL_FULL_DATADIR}/lscal/genicam"
    LSCAL_SOURCE_GENICAM_DIR="${CMAKE_CURRENT_SOURCE_DIR}/genicam")
  install(FILES genicam/lscal-fake-line-scan.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/lscal/genicam)
endif()
if(LSCAL_WITH_V4L2)
  # Raw ioctl + mmap streaming (linux/videodev2.h): no libv4l2 needed.
  target_sources(lscal_acquire PRIVATE src/v4l2/v4l2_frame_camera.cc)
  target_compile_definitions(lscal_acquire PRIVATE LSCAL_WITH_V4L2)
endif()
if(LSCAL_WITH_GPIOD)
  pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)
  target_sources(lscal_acquire PRIVATE src/gpiod/gpiod_devices.cc)
  target_link_libraries(lscal_acquire PRIVATE PkgConfig::GPIOD)
  target_compile_definitions(lscal_acquire PRIVATE LSCAL_WITH_GPIOD)
endif()
