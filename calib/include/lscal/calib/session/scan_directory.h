// A scan directory (docs/scan-format.md): one scan of a moving target, the frames the frame camera
// took at its trigger lines, and what the target is. Written by `lscal render --scan` (one image)
// and by a rig recording into a session (scan_writer.h: the scan in chunks, docs/session-format.md),
// read by `lscal calibrate-motion`. Every error names the file and the field and says what to do.
//
//   DIR/scan.json          this description (format lscal-scan, version 1 or 2)
//   DIR/scan.png           the scan: rows = lines u, columns = sensor pixels v; 8- or 16-bit grey
//   DIR/journal.jsonl      version 2, recorded: one line per completed chunk, trigger frame, lost
//                          line range and the end of the recording (instead of scan.png + triggers)
//   DIR/chunks/NAME.png    version 2, recorded: consecutive lines of the scan
//   DIR/frames/NAME.png    the frame camera's image at each trigger line
//   DIR/pattern.yaml       target kind pattern: the pattern description (architecture.md, "Files")
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/model/calibration_targets.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/model/scan_model.h"

namespace lscal {

inline constexpr const char* kScanFormatName = "lscal-scan";
// Version 2 added the recorded form (scan.journal: chunks, trigger timestamps, lost lines); a
// version 1 directory (one image, triggers in scan.json) is still read and still written by
// `lscal render --scan`.
inline constexpr int kScanFormatVersion = 2;
inline constexpr const char* kScanJournalFile = "journal.jsonl";

enum class ScanTargetKind { kChessboard, kPattern };
std::string_view to_string(ScanTargetKind kind);  // "chessboard" | "pattern"
Expected<ScanTargetKind> parse_scan_target_kind(std::string_view name);

struct ScanTrigger {
  int line = 0;       // the scan row at which the frame was taken (its pulse's line)
  std::string frame;  // its image, relative to the directory
  int64_t timestamp_ns = 0;  // recorded: the frame's exposure (CLOCK_MONOTONIC, capture.h); 0 = not recorded
  // Recorded: how the frame was paired with its pulse (kTriggered: the pulse exposed it; kTimestamp:
  // a streaming frame camera's frame nearest the pulse in time, `skew_ms` = its time - the pulse's),
  // kUnknown in scans recorded before the field.
  enum class Pairing { kUnknown, kTriggered, kTimestamp } paired = Pairing::kUnknown;
  double skew_ms = 0;
  // kTimestamp: the scan line (fractional) exposed at the frame's time, from the line stream's own
  // timestamps (scan_recorder.h); absent where the stream did not cover the frame's time.
  std::optional<double> exposure_line{};
  // The scan line at which the frame shows the target: exposure_line where recorded, else line.
  // The motion estimators take a frame's line from here only.
  double motion_line() const { return exposure_line.value_or(static_cast<double>(line)); }
};
std::string_view to_string(ScanTrigger::Pairing pairing);  // "unknown" | "triggered" | "timestamp"

// Recorded form: `lines` consecutive scan lines from `first_line`, in one image file.
struct ScanChunk {
  std::string file;  // relative to the directory
  int first_line = 0;
  int lines = 0;
  int64_t first_ns = 0, last_ns = 0;  // timestamps of its first and last line; 0 = not recorded
  int journal_line = 0;               // where it was read from (1-based; errors name it)
  int end_line() const { return first_line + lines; }
};

// Recorded form: lines the stream lost, with why ("missing packets", "frame-id gap", "buffer
// underrun", ...). Their rows in the assembled scan are 0.
struct ScanLoss {
  int first_line = 0;
  int lines = 0;
  std::string cause;
};

struct ScanDirectory {
  std::string dir;                 // where it was read from ("" when built in memory)
  std::string image = "scan.png";  // relative to dir
  int lines = 0;                   // rows of the scan
  int sensor_pixels = 0;           // columns of the scan
  int significant_bits = 8;        // 8, 12 or 16 (12-bit data in 16-bit PNGs)
  LineClock clock;
  ScanTargetKind target = ScanTargetKind::kChessboard;
  ChessboardTarget board;                    // kChessboard
  std::string pattern_file = "pattern.yaml";  // kPattern, relative to dir
  Pattern pattern;                           // kPattern, as read from pattern_file
  std::vector<ScanTrigger> triggers;         // in increasing line order
  // Recorded form (version 2, `journal` not empty): the scan is `chunks` (increasing, gaps only
  // where `lost` says), not `image`; `lines` is where the last complete chunk ends.
  std::string journal;
  int chunk_lines = 0;                       // the writer's chunk size (the last chunk may be shorter)
  std::vector<ScanChunk> chunks;
  std::vector<ScanLoss> lost;
  bool ended = false;                        // the journal has its end line
  std::string end_status;                    // "complete", "stopped" or "failed: ..." (the end line)
  std::vector<std::string> warnings;         // an interrupted recording, a torn journal line, frames past the last chunk

  bool recorded() const { return !journal.empty(); }
  // Its frames' pairing with the pulses: kTimestamp if any frame was paired by timestamp, and the
  // largest |skew_ms| of those (0 otherwise).
  ScanTrigger::Pairing frame_pairing() const;
  double max_frame_skew_ms() const;
  // How its frames were paired and which line each was taken at, in a sentence (report.html, the
  // scan's motion notes); "" when the scan does not say (recorded before the field).
  std::string frame_pairing_text() const;
  int lost_lines() const;
  std::string path(const std::string& relative) const { return dir.empty() ? relative : dir + "/" + relative; }
};

// scan.json's content (without "truth", which a renderer adds): version 1 (image and triggers),
// or for a recorded scan version 2 (scan.journal; the chunks and triggers are in the journal).
nlohmann::json scan_directory_to_json(const ScanDirectory& scan);
// Reads DIR/scan.json (and a recorded scan's journal), checks every field and that the files it
// names exist, and loads the pattern. A recorded scan whose recording was interrupted (kill -9,
// power loss) loads with every completed chunk, and says so in `warnings`.
Expected<ScanDirectory> load_scan_directory(const std::string& dir);
Expected<ScanDirectory> parse_scan_json(const std::string& text, const std::string& source_name);
// A recorded scan's journal (into `scan`: chunks, triggers, lost, end); `source_name` names the
// file in errors. A torn last line (a crash mid-append) is ignored with a warning.
Status parse_scan_journal(const std::string& text, const std::string& source_name, ScanDirectory& scan);

// The scan as one image, lines x sensor_pixels (CV_8U or CV_16U): scan.png, or the chunks put
// together (lost lines 0). Errors name the image (and the journal line of a chunk).
Expected<cv::Mat> read_scan_image(const ScanDirectory& scan);

}  // namespace lscal
