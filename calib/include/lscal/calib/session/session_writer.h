// Recording a session (session_format.h): crash-safe, one writer per session.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/file_io.h"  // write_file_atomically, with which the writer stores every file
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/scan_writer.h"
#include "lscal/calib/session/session_format.h"

namespace lscal {

// Appends poses to a session. Not thread-safe; one writer per session.
class SessionWriter {
 public:
  // Creates `directory` (which must not exist) with its manifest, the rig and pattern files and
  // an empty journal. The directory appears complete or not at all (built under a temporary name,
  // then renamed). manifest.software_version and created_utc are filled in when empty.
  static Expected<SessionWriter> create(const std::filesystem::path& directory, SessionManifest manifest,
                                        const RigFile& rig, const Pattern& pattern);
  // Opens an existing session to append to it (e.g. after a crash); drops a torn last journal line
  // and removes files in poses/ that no journal line references (an add_pose that never committed),
  // and scans/ directories whose creation was interrupted (hidden staging names).
  static Expected<SessionWriter> resume(const std::filesystem::path& directory);

  // Stores the pair as poses/<id>.frame.png and poses/<id>.line.png (record.frame_image and
  // line_image are set by the writer), then commits the journal line. Images: CV_8UC1 or CV_16UC1,
  // sizes as the rig says. When this returns ok the pose survives any crash.
  Status add_pose(PoseRecord record, const cv::Mat& frame_image, const cv::Mat& line_image);

  // Starts recording scan `id` ([A-Za-z0-9_-], 1..64, new) as scans/<id>/ (scan_writer.h).
  // `description`: the scan's sensor_pixels (the rig's), significant bits, line clock and target.
  Expected<ScanWriter> begin_scan(const std::string& id, const ScanDirectory& description);

  const std::filesystem::path& directory() const { return directory_; }
  const std::vector<std::string>& pose_ids() const { return pose_ids_; }

 private:
  SessionWriter() = default;
  std::filesystem::path directory_;
  SessionManifest manifest_;
  RigFile rig_;
  std::vector<std::string> pose_ids_;
};

}  // namespace lscal
