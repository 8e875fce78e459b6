// Private: the session's records as JSON, and the journal's lines; shared by the reader and the
// writer (session_format.cc).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/session/session_format.h"

namespace lscal::detail {

nlohmann::json to_json(const SessionManifest& manifest);
nlohmann::json to_json(const PoseRecord& pose);
// `source` names the file (and journal line) in errors.
Expected<SessionManifest> manifest_from_json(const nlohmann::json& j, const std::string& source);
Expected<PoseRecord> pose_from_json(const nlohmann::json& j, const std::string& source);

// The journal's lines; a last line without '\n' is a torn write and is not returned.
struct JournalText {
  std::vector<std::string> lines;
  bool torn_tail = false;
  size_t complete_bytes = 0;
};
JournalText split_journal(const std::string& text);

// The writers' parts (session_writer.cc), shared by the pose and the scan writer:
// a PNG of a non-empty single-channel 8/16-bit image, or an error naming `what` (`compression`
// 0: stored, no deflate, filter None — fast; 1..9: OpenCV's encoder at that zlib level);
Expected<std::string> encode_png(const cv::Mat& image, const std::string& what, int compression = 3);
// the journal commit (session_format.h): `line` (ending in '\n') appended with one write() on an
// O_APPEND descriptor and fdatasync'ed; on failure the file is cut back to its previous length, so
// a short write never leaves a line without its '\n'.
Status append_journal_line(const std::filesystem::path& journal, const std::string& line);
// `directory` created complete or not at all: `fill(staging)` writes its files into a temporary
// sibling ".NAME.creating.PID", which is then renamed to `directory` and the parent fsynced.
Status create_directory_atomically(const std::filesystem::path& directory,
                                   const std::function<Status(const std::filesystem::path& staging)>& fill);

}  // namespace lscal::detail
