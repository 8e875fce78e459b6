#include "support/session_support.h"

#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace lscal::testing {

TempDir::TempDir() {
  const char* base = std::getenv("TMPDIR");
  std::string templ = std::string(base && *base ? base : "/tmp") + "/lscal-test-XXXXXX";
  if (!::mkdtemp(templ.data())) throw std::runtime_error("mkdtemp failed for " + templ);
  path_ = templ;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

RigFile small_rig() {
  RigFile rig;
  rig.rig_id = "test-rig";
  rig.frame_camera = FrameCamera::pinhole(64, 48, 80.0, 80.0, 31.5, 23.5);
  rig.frame_camera_id = "v4l2:/dev/video0";
  rig.line_sensor_pixels = 256;
  rig.line_camera_id = "aravis:Fake-1";
  rig.nominal_f_px = 600.0;
  rig.nominal_v0_px = 128.0;
  return rig;
}

RigFile rig_file_of(const SimulatedRig& sim, const std::string& rig_id) {
  RigFile rig;
  rig.rig_id = rig_id;
  rig.frame_camera = sim.frame_camera;
  rig.line_sensor_pixels = sim.line_camera.intrinsics.sensor_pixels;
  rig.nominal_f_px = sim.line_camera.intrinsics.f;
  rig.nominal_v0_px = sim.line_camera.intrinsics.v0;
  return rig;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace lscal::testing
