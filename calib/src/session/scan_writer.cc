#include "lscal/calib/session/scan_writer.h"

#include <unistd.h>

#include <cmath>

#include "core/strprintf.h"
#include "lscal/calib/core/file_io.h"
#include "session/session_json.h"

namespace lscal {

using detail::strprintf;

namespace fs = std::filesystem;

Expected<ScanWriter> ScanWriter::create(const fs::path& directory, ScanDirectory description) {
  std::error_code ec;
  if (fs::exists(directory, ec))
    return Error(ErrorCode::kInvalidArgument, directory.string() + ": already exists; a new scan needs a new directory");
  description.journal = kScanJournalFile;
  description.image.clear();
  description.lines = 0;
  description.triggers.clear(), description.chunks.clear(), description.lost.clear();
  if (description.sensor_pixels < 2) return Error(ErrorCode::kInvalidArgument, "scan: sensor_pixels must be at least 2");
  if (description.significant_bits != 8 && description.significant_bits != 12 && description.significant_bits != 16)
    return Error(ErrorCode::kInvalidArgument, "scan: significant_bits must be 8, 12 or 16");
  if (Status s = description.clock.check(); !s) return s.error().with_context("scan: line_clock");
  Status s = detail::create_directory_atomically(directory, [&](const fs::path& staging) -> Status {
    std::error_code e;
    fs::create_directories(staging / "chunks", e);
    fs::create_directories(staging / "frames", e);
    Status st = write_file_atomically(staging / kScanJournalFile, "");
    if (st && description.target == ScanTargetKind::kPattern)
      st = write_file_atomically(staging / description.pattern_file, pattern_to_yaml(description.pattern));
    if (st) st = write_file_atomically(staging / "scan.json", scan_directory_to_json(description).dump(2) + "\n");
    return st;
  });
  if (!s) return s.error();
  ScanWriter w;
  w.directory_ = directory;
  w.description_ = std::move(description);
  w.description_.dir = directory.string();
  return w;
}

Status ScanWriter::commit(const fs::path& file, const std::string& bytes, const nlohmann::json& record) {
  if (finished_) return Error(ErrorCode::kInvalidArgument, directory_.string() + ": the scan is finished");
  if (!file.empty())
    if (Status s = write_file_atomically(file, bytes); !s) return s;
  if (Status s = detail::append_journal_line(directory_ / kScanJournalFile, record.dump() + "\n"); !s) {
    if (!file.empty()) ::unlink(file.c_str());
    return s;
  }
  return Status::ok();
}

Status ScanWriter::add_chunk(int first_line, const cv::Mat& lines, int64_t first_ns, int64_t last_ns) {
  const int want = description_.significant_bits > 8 ? CV_16U : CV_8U;
  if (first_line != next_line_)
    return Error(ErrorCode::kInvalidArgument, strprintf("%s: a chunk from line %d, but the scan's next line is %d (record a loss with add_lost)",
                                                        directory_.c_str(), first_line, next_line_));
  if (lines.empty() || lines.cols != description_.sensor_pixels || lines.depth() != want)
    return Error(ErrorCode::kInvalidArgument,
                 strprintf("%s: a chunk must be %d pixels wide and %d-bit (got %d x %d, depth %d)", directory_.c_str(),
                           description_.sensor_pixels, want == CV_16U ? 16 : 8, lines.cols, lines.rows, lines.depth()));
  const std::string name = strprintf("chunks/%09d.png", first_line);
  // Level 1 by default: the chunks are written while the scan streams; the size barely differs.
  auto png = detail::encode_png(lines, directory_.string() + ": chunk at line " + std::to_string(first_line), chunk_compression_);
  if (!png) return png.error();
  const nlohmann::json record = {
      {"chunk", {{"file", name}, {"first_line", first_line}, {"lines", lines.rows}, {"timestamps_ns", {first_ns, last_ns}}}}};
  if (Status s = commit(directory_ / name, *png, record); !s) return s;
  next_line_ += lines.rows;
  ++chunks_;
  return Status::ok();
}

Status ScanWriter::set_chunk_compression(int level) {
  if (level < 0 || level > 9)
    return Error(ErrorCode::kInvalidArgument, strprintf("%s: chunk compression must be a zlib level in [0, 9] (got %d)", directory_.c_str(), level));
  chunk_compression_ = level;
  return Status::ok();
}

Status ScanWriter::add_lost(int first_line, int lines, const std::string& cause) {
  if (first_line != next_line_ || lines < 1)
    return Error(ErrorCode::kInvalidArgument, strprintf("%s: a loss of %d lines from line %d, but the scan's next line is %d",
                                                        directory_.c_str(), lines, first_line, next_line_));
  if (Status s = commit({}, {}, {{"lost", {{"first_line", first_line}, {"lines", lines}, {"cause", cause}}}}); !s) return s;
  next_line_ += lines;
  return Status::ok();
}

Status ScanWriter::add_frame(int line, const cv::Mat& image, int64_t timestamp_ns) {
  ScanTrigger t;
  t.line = line;
  t.timestamp_ns = timestamp_ns;
  return add_frame(t, image);
}

Status ScanWriter::add_frame(const ScanTrigger& trigger, const cv::Mat& image) {
  const int line = trigger.line;
  if (trigger.exposure_line && !(*trigger.exposure_line >= 0 && std::isfinite(*trigger.exposure_line)))
    return Error(ErrorCode::kInvalidArgument, strprintf("%s: the frame at line %d: exposure line %g must be finite and >= 0",
                                                        directory_.c_str(), line, *trigger.exposure_line));
  if (line <= last_trigger_ || line < 0)
    return Error(ErrorCode::kInvalidArgument, strprintf("%s: a frame at line %d after one at line %d: triggers must be in increasing line order",
                                                        directory_.c_str(), line, last_trigger_));
  const std::string name = strprintf("frames/line_%06d.png", line);
  // Level 3 as a pose's frame; stored as well when the chunks are (the scan's rate asked for it).
  auto png = detail::encode_png(image, directory_.string() + ": frame at line " + std::to_string(line), chunk_compression_ == 0 ? 0 : 3);
  if (!png) return png.error();
  nlohmann::json fields = {{"line", line}, {"frame", name}, {"timestamp_ns", trigger.timestamp_ns}};
  if (trigger.paired != ScanTrigger::Pairing::kUnknown) fields["paired"] = std::string(to_string(trigger.paired));
  if (trigger.paired == ScanTrigger::Pairing::kTimestamp) fields["skew_ms"] = trigger.skew_ms;
  if (trigger.exposure_line) fields["exposure_line"] = *trigger.exposure_line;
  const nlohmann::json record = {{"trigger", fields}};
  if (Status s = commit(directory_ / name, *png, record); !s) return s;
  last_trigger_ = line;
  ++frames_;
  return Status::ok();
}

Status ScanWriter::finish(const std::string& status) {
  if (Status s = commit({}, {}, {{"end", {{"lines", next_line_}, {"status", status}}}}); !s) return s;
  finished_ = true;
  return Status::ok();
}

}  // namespace lscal
