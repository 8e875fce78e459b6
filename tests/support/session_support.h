// Helpers for the session, rig-file, report and calibrate-command tests.
#pragma once

#include <filesystem>
#include <string>

#include "lscal/calib/rig_file.h"
#include "lscal/calib/simulation.h"

namespace lscal::testing {

// A fresh directory under $TMPDIR (or /tmp), removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// A rig with a tiny frame camera (64 x 48) and a 256-pixel line sensor, for format tests.
RigFile small_rig();
// The rig file of a simulated rig (frame camera and line sensor), with nominal f and v0.
RigFile rig_file_of(const SimulatedRig& rig, const std::string& rig_id);

std::string read_file(const std::filesystem::path& path);

}  // namespace lscal::testing
