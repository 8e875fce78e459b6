// A recorded session: what a rig writes and everything downstream reads (docs/session-format.md).
// This header: the layout, the records and the name rules; session_reader.h reads a session,
// session_writer.h records one, detection_cache.h keeps what `lscal calibrate` detected in it.
//
//   SESSION/
//     session.json        manifest: format + version, software version, rig id, creation time,
//                         the rig and pattern files, capture settings
//     rig.yaml            the rig file the session was recorded with (rig_file.h), copied in
//     pattern.yaml        the pattern file (pattern.h), copied in
//     journal.jsonl       one JSON line per completed pose, appended, never rewritten
//     poses/<id>.frame.png, poses/<id>.line.png   the stereo pair of each pose (8/16-bit, lossless)
//     scans/<id>/         each recorded scan: a scan directory in its recorded form (scan_directory.h,
//                         scan_writer.h): scan.json, journal.jsonl, chunks/, frames/
//     cache/<id>.detections.json                  detections cached by `lscal calibrate`
//     result.yaml, result.json, report.html       outputs of `lscal calibrate`
//
// Crash safety: every file is written to a temporary name, fsynced, renamed and its directory
// fsynced; a pose becomes part of the session only when its journal line (written with one
// write() and fdatasync'ed after both images are durable) is complete. A reader ignores a torn
// last line, so killing the writer at any instant leaves a session that loads with every pose
// whose add_pose() returned.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/scan_directory.h"

namespace lscal {

inline constexpr const char* kSessionFormatName = "lscal-session";
// Version 2 added the significant bits of each image (12-bit data in 16-bit PNGs); version 1
// sessions are still read (their images use every bit of their container).
inline constexpr int kSessionFormatVersion = 2;
inline constexpr const char* kSessionManifestFile = "session.json";
inline constexpr const char* kSessionJournalFile = "journal.jsonl";

// The version of this lscal build ("0.1.0"), written into every manifest.
const char* software_version();

// How both cameras were set up when the session was recorded. Zero / empty means "not recorded".
struct CaptureSettings {
  int line_width_px = 0;          // pixels per line-scan line (the sensor width)
  int lines_per_capture = 0;      // lines in one line-scan capture (the image height)
  double line_rate_hz = 0.0;
  double line_exposure_us = 0.0;  // nominal; each pose records the exposure actually used
  double line_gain_db = 0.0;
  int frame_width_px = 0;
  int frame_height_px = 0;
  double frame_exposure_us = 0.0;
  double frame_gain_db = 0.0;
  int bit_depth = 8;              // 8 or 16, of the line-scan captures (frame images: 8 or 16 each)
  // Significant bits of each camera's samples (version 2): 12 for a Mono12 camera writing 16-bit
  // PNGs, whose values stay below 4096. 0: every bit of the image's container (8 or 16). A pose's
  // own record overrides these.
  int line_significant_bits = 0;
  int frame_significant_bits = 0;
  std::string trigger;            // what fires both cameras, e.g. "gpio:gpiochip0:17"
};

struct SessionManifest {
  int format_version = kSessionFormatVersion;
  std::string software_version;  // of the writer
  std::string rig_id;
  std::string created_utc;       // ISO 8601, e.g. 2026-12-13T12:30:00Z
  std::string rig_file = "rig.yaml";
  std::string pattern_file = "pattern.yaml";
  std::string journal_file = kSessionJournalFile;
  CaptureSettings capture;
};

// One pose: the stereo pair and how it was taken. Timestamps are nanoseconds of one clock
// (CLOCK_MONOTONIC of the recording host); 0 = not recorded.
struct PoseRecord {
  std::string id;                  // unique; [A-Za-z0-9_-], 1..64 characters
  uint64_t trigger_sequence = 0;   // the trigger pulse's sequence number
  std::string frame_image;         // file names relative to the session directory
  std::string line_image;
  int64_t trigger_ns = 0;
  int64_t line_buffer_ns = 0;      // line-scan buffer timestamp
  int64_t frame_buffer_ns = 0;     // frame buffer timestamp
  double sync_skew_us = 0.0;       // measured frame-vs-line exposure start difference
  double line_exposure_us = 0.0;
  double frame_exposure_us = 0.0;
  std::string line_camera_id;
  std::string frame_camera_id;
  // Significant bits of this pose's images (version 2); 0: the manifest's capture settings.
  int line_significant_bits = 0;
  int frame_significant_bits = 0;
  std::string note;
};

// A pose left out of a session loaded with skip_bad_poses: its journal line or images are bad.
struct BadPose {
  std::string id;        // "" when the journal line is too damaged to tell
  std::string where;     // the journal file (and line)
  std::string reason;    // the error, naming the file and field
  int journal_line = 0;  // 1-based; 0 when the fault is in an image
};

struct Session {
  std::filesystem::path directory;
  SessionManifest manifest;
  RigFile rig;
  Pattern pattern;
  std::vector<PoseRecord> poses;  // journal order
  std::vector<std::string> warnings;  // e.g. a torn last journal line from a crash, ignored
  std::vector<BadPose> bad_poses;     // with SessionLoadOptions::skip_bad_poses: poses left out
  std::vector<ScanDirectory> scans;   // scans/<id>/, by id; their warnings are also in `warnings`

  std::filesystem::path path_of(const std::string& relative) const { return directory / relative; }
  const PoseRecord* find_pose(const std::string& id) const;
  // The id of a scan: its directory's name.
  static std::string scan_id(const ScanDirectory& scan) { return std::filesystem::path(scan.dir).filename().string(); }
};

enum class PoseImage { kFrame, kLine };
// The significant bits of one image of a pose: its own record, else the manifest's, else 0 (the
// container's: 8 for CV_8U, 16 for CV_16U).
int significant_bits(const Session& session, const PoseRecord& pose, PoseImage which);
// 0, or 8..16: what a record may state (the images are 8 or 16 bit).
Status check_significant_bits(int bits, const std::string& field);

// File-name rules of the format: relative, '/'-separated, no "..", no empty or hidden components,
// characters [A-Za-z0-9._/-] only. `field` names the offending field in the error.
Status check_relative_file_name(const std::string& name, const std::string& field);
Status check_pose_id(const std::string& id, const std::string& field);

}  // namespace lscal
