// Recording a scan (scan_directory.h, recorded form; docs/session-format.md, "Scans"): as crash-safe
// as a session's poses. The scan arrives in chunks of consecutive lines; each chunk, frame and lost
// line range is stored with the one durable write and committed by its journal line
// (session_format.h), so a writer killed at any instant leaves a scan that loads with every chunk
// and frame whose call returned.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <opencv2/core/mat.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/session/scan_directory.h"

namespace lscal {

// Not thread-safe; one writer per scan. A failed call (disk full, I/O error) leaves the scan as it
// was before it (its file removed, the journal cut back): the caller stops and calls finish(),
// which may fail too when the disk is full; the scan then has no end line and loads as
// interrupted, with every chunk stored before the failure.
class ScanWriter {
 public:
  // Creates `directory` (which must not exist) with scan.json (version 2: `description` with its
  // journal set) and an empty journal, complete or not at all. `description.sensor_pixels`,
  // significant_bits, clock and target are what the scan is; lines, chunks and triggers are ignored.
  static Expected<ScanWriter> create(const std::filesystem::path& directory, ScanDirectory description);

  // The next `lines.rows` lines from `first_line` (= next_line(): chunks follow each other; a gap
  // is recorded with add_lost first) as chunks/LLLLLLLLL.png. CV_8UC1 for 8 significant bits,
  // else CV_16UC1; sensor_pixels wide. `first_ns`, `last_ns`: its first and last line's time.
  Status add_chunk(int first_line, const cv::Mat& lines, int64_t first_ns = 0, int64_t last_ns = 0);
  // The zlib level of the chunks' PNGs (default 1; frames: 3). 0 stores chunks and frames
  // uncompressed (filter None, stored deflate blocks: ~2 us per 2048-pixel line instead of 13-60 us
  // at level 1, for a line rate the encoder would not keep up with; the files are as large as the
  // pixels). Errors: a level outside [0, 9].
  Status set_chunk_compression(int level);
  int chunk_compression() const { return chunk_compression_; }
  // Lines [first_line, first_line + lines) that the stream lost (first_line = next_line()), and why.
  Status add_lost(int first_line, int lines, const std::string& cause);
  // The frame camera's image triggered at scan line `line` (increasing from call to call) as
  // frames/line_NNNNNN.png. It may arrive before the chunk that holds its line.
  Status add_frame(int line, const cv::Mat& image, int64_t timestamp_ns = 0);
  // The same with how it was paired (trigger.line, timestamp_ns, paired, skew_ms, exposure_line;
  // trigger.frame is ignored: the writer names the file).
  Status add_frame(const ScanTrigger& trigger, const cv::Mat& image);
  // The end line: `status` "complete", "stopped" or "failed: <why>". Nothing may follow.
  Status finish(const std::string& status);

  int next_line() const { return next_line_; }
  int chunks() const { return chunks_; }
  int frames() const { return frames_; }
  const std::filesystem::path& directory() const { return directory_; }
  const ScanDirectory& description() const { return description_; }  // what scan.json says

 private:
  ScanWriter() = default;
  Status commit(const std::filesystem::path& file, const std::string& bytes, const nlohmann::json& record);
  std::filesystem::path directory_;
  ScanDirectory description_;
  int next_line_ = 0;
  int last_trigger_ = -1;
  int chunks_ = 0;
  int frames_ = 0;
  int chunk_compression_ = 1;
  bool finished_ = false;
};

}  // namespace lscal
