#include "lscal/calib/session/session_reader.h"

#include <algorithm>
#include <set>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "lscal/calib/core/file_io.h"
#include "session/session_json.h"

namespace lscal {

using nlohmann::json;
namespace fs = std::filesystem;
using detail::JournalText;
using detail::manifest_from_json;
using detail::pose_from_json;
using detail::split_journal;

namespace {

Status check_image(const cv::Mat& image, const fs::path& path, int want_width, int want_height, const char* what) {
  if (image.empty())
    return Error(ErrorCode::kParse, path.string() + ": cannot decode the " + std::string(what) +
                                        " image (PNG or TIFF, 8 or 16 bit, single channel expected)");
  if (image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U))
    return Error(ErrorCode::kInvalidArgument, path.string() + ": the " + std::string(what) +
                                                  " image must be single-channel 8 or 16 bit (got " +
                                                  std::to_string(image.channels()) + " channels, depth " +
                                                  std::to_string(image.depth()) + ")");
  if ((want_width > 0 && image.cols != want_width) || (want_height > 0 && image.rows != want_height)) {
    const std::string want = std::to_string(want_width) + " x " + (want_height > 0 ? std::to_string(want_height) : "any");
    return Error(ErrorCode::kInvalidArgument, path.string() + ": the " + std::string(what) + " image is " +
                                                  std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                                                  " pixels but the rig file says " + want + " (width x height)");
  }
  return Status::ok();
}

// The pose id of a journal line too damaged to parse, when it can still be read, so that the
// operator is told which pose was lost; "" when not. The first `"pose_id" : "ID"` with ID of
// [A-Za-z0-9_-]{1,64}, scanned by hand: std::regex recurses per character and overflowed the stack
// on a line with a long run of spaces (found by tests/fuzz/fuzz_session_journal).
std::string guess_pose_id(const std::string& line) {
  static const std::string kKey = "\"pose_id\"";
  auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r'; };
  auto id_char = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  };
  const size_t n = line.size();
  for (size_t at = line.find(kKey); at != std::string::npos; at = line.find(kKey, at + 1)) {
    size_t i = at + kKey.size();
    while (i < n && space(line[i])) ++i;
    if (i == n || line[i] != ':') continue;
    ++i;
    while (i < n && space(line[i])) ++i;
    if (i == n || line[i] != '"') continue;
    const size_t start = ++i;
    while (i < n && i - start <= 64 && id_char(line[i])) ++i;
    if (i < n && line[i] == '"' && i > start && i - start <= 64) return line.substr(start, i - start);
  }
  return std::string();
}


}  // namespace

// ---------------------------------------------------------------------------------------------
// In-memory readers.

Expected<SessionManifest> parse_session_manifest(const std::string& text, const std::string& source_name) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e400
    return Error(ErrorCode::kParse, source_name + ": not valid JSON: " + e.what());
  }
  return manifest_from_json(j, source_name);
}

Expected<Journal> parse_journal(const std::string& text, const std::string& source_name, bool skip_bad_poses,
                                const std::function<Status(const std::string&, const std::string&)>& check_file) {
  const JournalText lines = split_journal(text);
  Journal journal;
  journal.torn_tail = lines.torn_tail;
  std::set<std::string> ids;
  std::set<std::string> files;
  // One pose's fault: fatal, or (skip_bad_poses) that pose left out and named.
  auto fault = [&](const std::string& id, const std::string& where, const Error& e, size_t line) -> std::optional<Error> {
    if (!skip_bad_poses) return e;
    journal.bad_poses.push_back({id, where, e.message, static_cast<int>(line)});
    return std::nullopt;
  };
  for (size_t i = 0; i < lines.lines.size(); ++i) {
    const std::string where = source_name + " line " + std::to_string(i + 1);
    if (lines.lines[i].empty()) continue;
    json j;
    try {
      j = json::parse(lines.lines[i]);
    } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e400
      if (auto err = fault(guess_pose_id(lines.lines[i]), where, Error(ErrorCode::kParse, where + ": not valid JSON: " + e.what()), i + 1))
        return *err;
      continue;
    }
    auto pose = pose_from_json(j, where);
    if (!pose) {
      if (auto err = fault(guess_pose_id(lines.lines[i]), where, pose.error(), i + 1)) return *err;
      continue;
    }
    if (ids.count(pose->id)) {
      if (auto err = fault(pose->id, where, Error(ErrorCode::kInvalidArgument, where + ": field 'pose_id': '" + pose->id +
                                                                            "' is used by an earlier pose; pose ids must be unique"), i + 1))
        return *err;
      continue;
    }
    std::optional<Error> bad_file;
    for (const std::string& f : {pose->frame_image, pose->line_image}) {
      if (files.count(f)) {
        bad_file = Error(ErrorCode::kInvalidArgument, where + ": image file '" + f + "' is used by an earlier pose");
      } else if (check_file) {
        if (Status st = check_file(f, where); !st) bad_file = st.error();
      }
      if (bad_file) break;
    }
    if (bad_file) {
      if (auto err = fault(pose->id, where, *bad_file, i + 1)) return *err;
      continue;
    }
    ids.insert(pose->id);
    files.insert(pose->frame_image);
    files.insert(pose->line_image);
    journal.poses.push_back(*pose);
    journal.line_numbers.push_back(i + 1);
  }
  return journal;
}

// ---------------------------------------------------------------------------------------------
// Reader.

Expected<cv::Mat> read_pose_image(const Session& session, const PoseRecord& pose, PoseImage which) {
  const bool frame = which == PoseImage::kFrame;
  const fs::path path = session.path_of(frame ? pose.frame_image : pose.line_image);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    return Error(ErrorCode::kNotFound, path.string() + ": missing (the " + std::string(frame ? "frame image" : "line-scan capture") +
                                           " of pose '" + pose.id + "' in the journal)");
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  cv::Mat image;  // empty when the bytes are no image: check_image names the file
  try {
    if (!bytes->empty()) image = cv::imdecode(cv::Mat(1, static_cast<int>(bytes->size()), CV_8U, bytes->data()), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
  }
  const Status s = frame ? check_image(image, path, session.rig.frame_camera.width, session.rig.frame_camera.height, "frame")
                         : check_image(image, path, session.rig.line_sensor_pixels, 0, "line-scan");
  if (!s) return s.error();
  const int bits = significant_bits(session, pose, which);
  const int container = image.depth() == CV_8U ? 8 : 16;
  if (bits > container)
    return Error(ErrorCode::kInvalidArgument, path.string() + ": the journal (or the manifest) gives the " +
                                                  std::string(frame ? "frame image" : "line-scan capture") + " of pose '" + pose.id +
                                                  "' " + std::to_string(bits) + " significant bits, but the image is " +
                                                  std::to_string(container) + "-bit");
  return image;
}

Expected<Session> load_session(const fs::path& directory, const SessionLoadOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(directory, ec))
    return Error(ErrorCode::kNotFound, directory.string() + ": not a directory (a session is a directory with " +
                                           kSessionManifestFile + ")");
  Session session;
  session.directory = directory;
  const fs::path manifest_path = directory / kSessionManifestFile;
  if (!fs::exists(manifest_path, ec))
    return Error(ErrorCode::kNotFound, manifest_path.string() + ": missing: not an lscal session (or one whose "
                                                                "creation was interrupted)");
  auto text = read_file(manifest_path);
  if (!text) return text.error();
  auto manifest = parse_session_manifest(*text, manifest_path.string());
  if (!manifest) return manifest.error();
  session.manifest = *manifest;

  auto rig = load_rig_file(session.path_of(session.manifest.rig_file).string());
  if (!rig) return rig.error().with_context(std::string("rig file named by ") + kSessionManifestFile);
  session.rig = *rig;
  auto pattern = load_pattern(session.path_of(session.manifest.pattern_file).string());
  if (!pattern) return pattern.error().with_context(std::string("pattern file named by ") + kSessionManifestFile);
  session.pattern = *pattern;

  const fs::path journal_path = session.path_of(session.manifest.journal_file);
  auto journal_text = read_file(journal_path);
  if (!journal_text) return Error(ErrorCode::kNotFound, journal_path.string() + ": missing or unreadable journal");
  std::error_code file_ec;
  auto journal = parse_journal(*journal_text, journal_path.string(), options.skip_bad_poses,
                               [&](const std::string& f, const std::string& where) -> Status {
                                 if (!fs::is_regular_file(session.path_of(f), file_ec))
                                   return Error(ErrorCode::kNotFound, session.path_of(f).string() +
                                                                          ": missing (named by " + where + ")");
                                 return Status::ok();
                               });
  if (!journal) return journal.error();
  if (journal->torn_tail)
    session.warnings.push_back(journal_path.string() + ": the last line is incomplete (a write interrupted by a crash); "
                               "that pose was not completed and is ignored");
  session.poses = std::move(journal->poses);
  session.bad_poses = std::move(journal->bad_poses);
  // A pose whose images are bad: fatal, or (skip_bad_poses) that pose left out and named.
  auto fault = [&](const std::string& id, const std::string& where, const Error& e) -> std::optional<Error> {
    if (!options.skip_bad_poses) return e;
    session.bad_poses.push_back({id, where, e.message, 0});  // an image: no journal line
    return std::nullopt;
  };
  if (options.check_images) {
    std::vector<PoseRecord> good;
    for (const PoseRecord& p : session.poses) {
      std::optional<Error> bad_image;
      for (PoseImage which : {PoseImage::kFrame, PoseImage::kLine}) {
        auto image = read_pose_image(session, p, which);
        if (!image) {
          bad_image = image.error();
          break;
        }
      }
      if (bad_image) {
        if (auto err = fault(p.id, session.path_of(session.manifest.journal_file).string(), *bad_image)) return *err;
        continue;
      }
      good.push_back(p);
    }
    session.poses = std::move(good);
  }
  // Scans: every directory in scans/ but hidden ones (a creation the writer never finished).
  std::vector<fs::path> scan_dirs;
  for (fs::directory_iterator it(directory / "scans", ec), end; !ec && it != end; it.increment(ec))
    if (it->is_directory(ec) && !it->path().filename().string().starts_with(".")) scan_dirs.push_back(it->path());
  std::sort(scan_dirs.begin(), scan_dirs.end());
  for (const fs::path& d : scan_dirs) {
    auto scan = load_scan_directory(d.string());
    if (!scan) {
      if (!options.skip_bad_poses) return scan.error();
      session.warnings.push_back("scan '" + d.filename().string() + "' left out: " + scan.error().message);
      continue;
    }
    if (scan->recorded() && scan->sensor_pixels != session.rig.line_sensor_pixels) {
      Error e(ErrorCode::kInvalidArgument, (d / "scan.json").string() + ": scan.sensor_pixels: " + std::to_string(scan->sensor_pixels) +
                                               ", but the session's rig file says line_camera.sensor_pixels " +
                                               std::to_string(session.rig.line_sensor_pixels));
      if (!options.skip_bad_poses) return e;
      session.warnings.push_back("scan '" + d.filename().string() + "' left out: " + e.message);
      continue;
    }
    for (const std::string& w : scan->warnings) session.warnings.push_back("scan '" + d.filename().string() + "': " + w);
    session.scans.push_back(std::move(*scan));
  }
  return session;
}


}  // namespace lscal
