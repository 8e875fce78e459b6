#include "lscal/calib/session/scan_directory.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include <opencv2/core.hpp>

#include "core/json_fields.h"
#include "core/strprintf.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/session/session_format.h"
#include "session/session_json.h"

namespace lscal {

using detail::strprintf;

std::string_view to_string(ScanTargetKind kind) { return kind == ScanTargetKind::kChessboard ? "chessboard" : "pattern"; }

Expected<ScanTargetKind> parse_scan_target_kind(std::string_view name) {
  if (name == "chessboard") return ScanTargetKind::kChessboard;
  if (name == "pattern") return ScanTargetKind::kPattern;
  return Error(ErrorCode::kInvalidArgument, "scan target '" + std::string(name) + "': must be chessboard or pattern");
}

nlohmann::json scan_directory_to_json(const ScanDirectory& s) {
  nlohmann::json clock;
  if (s.clock.kind == LineClock::Kind::kTime) {
    clock = {{"kind", "time"}, {"line_rate_hz", s.clock.line_rate_hz}};
  } else {
    clock = {{"kind", "encoder"}, {"metres_per_tick", s.clock.metres_per_tick}, {"encoder_divider", s.clock.encoder_divider}};
  }
  nlohmann::json target = {{"kind", std::string(to_string(s.target))}};
  if (s.target == ScanTargetKind::kChessboard) {
    target["inner_cols"] = s.board.inner_cols;
    target["inner_rows"] = s.board.inner_rows;
    target["square_m"] = s.board.square;
  } else {
    target["pattern"] = s.pattern_file;
  }
  if (s.recorded()) {
    nlohmann::json scan = {{"journal", s.journal}, {"sensor_pixels", s.sensor_pixels}, {"significant_bits", s.significant_bits}};
    if (s.chunk_lines > 0) scan["chunk_lines"] = s.chunk_lines;
    return {{"format", kScanFormatName}, {"format_version", 2}, {"scan", scan}, {"line_clock", clock}, {"target", target}};
  }
  nlohmann::json triggers = nlohmann::json::array();
  for (const ScanTrigger& t : s.triggers) triggers.push_back({{"line", t.line}, {"frame", t.frame}});
  return {{"format", kScanFormatName},
          {"format_version", 1},
          {"scan", {{"image", s.image}, {"lines", s.lines}, {"sensor_pixels", s.sensor_pixels}, {"significant_bits", s.significant_bits}}},
          {"line_clock", clock},
          {"target", target},
          {"triggers", triggers}};
}

Expected<ScanDirectory> parse_scan_json(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    return Error(ErrorCode::kParse, source + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) return Error(ErrorCode::kParse, source + ": must be a JSON object (a scan description, docs/scan-format.md)");
  detail::JsonReader r(source);
  ScanDirectory s;
  const std::string format = r.string(j, "format");
  if (!r.failed() && format != kScanFormatName) r.fail("format", "is '" + format + "', must be '" + kScanFormatName + "'");
  const int version = r.int32(j, "format_version");
  if (!r.failed() && (version < 1 || version > kScanFormatVersion))
    r.fail("format_version", std::to_string(version) + " is not supported (this lscal reads versions 1 to " +
                                 std::to_string(kScanFormatVersion) + "; a newer lscal wrote it: upgrade)");
  if (const auto* scan = r.object(j, "scan")) {
    detail::JsonReader rs = r.at("scan");
    if (version >= 2 && scan->contains("journal")) {
      s.journal = rs.string(*scan, "journal");
      s.chunk_lines = rs.int32(*scan, "chunk_lines", false);
      s.image.clear();
      if (!rs.failed())
        if (Status st = check_relative_file_name(s.journal, "scan.journal"); !st) return st.error().with_context(source);
      for (const char* key : {"image", "lines"})
        if (!rs.failed() && scan->contains(key))
          rs.fail(key, "a recorded scan (scan.journal) has its lines in the journal's chunks: remove this field");
      if (!rs.failed() && s.chunk_lines < 0) rs.fail("chunk_lines", "must be positive (or absent)");
    } else {
      s.image = rs.string(*scan, "image");
      s.lines = rs.int32(*scan, "lines");
    }
    s.sensor_pixels = rs.int32(*scan, "sensor_pixels");
    s.significant_bits = rs.int32(*scan, "significant_bits", false);
    if (!scan->contains("significant_bits")) s.significant_bits = 8;
    if (!rs.failed() && !s.recorded() && s.lines < 2) rs.fail("lines", "must be at least 2");
    if (!rs.failed() && s.sensor_pixels < 2) rs.fail("sensor_pixels", "must be at least 2");
    if (!rs.failed() && s.significant_bits != 8 && s.significant_bits != 12 && s.significant_bits != 16)
      rs.fail("significant_bits", "must be 8, 12 or 16");
    if (rs.failed()) return rs.error();
  }
  if (const auto* clock = r.object(j, "line_clock")) {
    detail::JsonReader rc = r.at("line_clock");
    const std::string kind = rc.string(*clock, "kind");
    if (kind == "time") {
      s.clock.kind = LineClock::Kind::kTime;
      s.clock.line_rate_hz = rc.number(*clock, "line_rate_hz");
    } else if (kind == "encoder") {
      s.clock.kind = LineClock::Kind::kEncoder;
      s.clock.metres_per_tick = rc.number(*clock, "metres_per_tick");
      s.clock.encoder_divider = rc.int32(*clock, "encoder_divider");
    } else if (!rc.failed()) {
      rc.fail("kind", "is '" + kind + "', must be time or encoder");
    }
    if (rc.failed()) return rc.error();
    if (Status st = s.clock.check(); !st) return st.error().with_context(source + ": line_clock");
  }
  if (const auto* target = r.object(j, "target")) {
    detail::JsonReader rt = r.at("target");
    const std::string kind = rt.string(*target, "kind");
    if (rt.failed()) return rt.error();
    auto k = parse_scan_target_kind(kind);
    if (!k) return k.error().with_context(source + ": target.kind");
    s.target = *k;
    if (s.target == ScanTargetKind::kChessboard) {
      s.board.inner_cols = rt.int32(*target, "inner_cols");
      s.board.inner_rows = rt.int32(*target, "inner_rows");
      s.board.square = rt.number(*target, "square_m");
      if (rt.failed()) return rt.error();
      if (Status st = s.board.check(); !st) return st.error().with_context(source + ": target");
    } else {
      s.pattern_file = rt.string(*target, "pattern");
      if (rt.failed()) return rt.error();
    }
  }
  if (s.recorded() && j.contains("triggers"))
    r.fail("triggers", "a recorded scan (scan.journal) has its triggers in the journal: remove this field");
  if (r.failed()) return r.error();
  if (const auto* triggers = s.recorded() ? nullptr : r.array(j, "triggers")) {
    std::set<std::string> frames;
    for (size_t i = 0; i < triggers->size(); ++i) {
      detail::JsonReader rt = r.at("triggers").at(i);
      const auto& t = (*triggers)[i];
      if (!t.is_object()) {
        rt.fail("", "must be an object {line, frame}");
        return rt.error();
      }
      ScanTrigger tr;
      tr.line = rt.int32(t, "line");
      tr.frame = rt.string(t, "frame");
      if (rt.failed()) return rt.error();
      if (tr.line < 0 || tr.line >= s.lines)
        rt.fail("line", std::to_string(tr.line) + " is not a line of the scan (0.." + std::to_string(s.lines - 1) + ")");
      else if (!s.triggers.empty() && tr.line <= s.triggers.back().line)
        rt.fail("line", "triggers must be in increasing line order (" + std::to_string(tr.line) + " after " +
                            std::to_string(s.triggers.back().line) + ")");
      else if (!frames.insert(tr.frame).second)
        rt.fail("frame", "'" + tr.frame + "' is named by two triggers");
      if (rt.failed()) return rt.error();
      s.triggers.push_back(tr);
    }
  }
  if (r.failed()) return r.error();
  return s;
}

std::string_view to_string(ScanTrigger::Pairing pairing) {
  switch (pairing) {
    case ScanTrigger::Pairing::kTriggered: return "triggered";
    case ScanTrigger::Pairing::kTimestamp: return "timestamp";
    case ScanTrigger::Pairing::kUnknown: break;
  }
  return "unknown";
}

ScanTrigger::Pairing ScanDirectory::frame_pairing() const {
  ScanTrigger::Pairing p = ScanTrigger::Pairing::kUnknown;
  for (const ScanTrigger& t : triggers)
    if (t.paired == ScanTrigger::Pairing::kTimestamp) return t.paired;
    else if (t.paired != ScanTrigger::Pairing::kUnknown) p = t.paired;
  return p;
}

double ScanDirectory::max_frame_skew_ms() const {
  double m = 0;
  for (const ScanTrigger& t : triggers)
    if (t.paired == ScanTrigger::Pairing::kTimestamp) m = std::max(m, std::abs(t.skew_ms));
  return m;
}

std::string ScanDirectory::frame_pairing_text() const {
  const ScanTrigger::Pairing p = frame_pairing();
  if (p == ScanTrigger::Pairing::kUnknown) return {};
  if (p == ScanTrigger::Pairing::kTriggered) return "frames triggered by the pulses, each at its pulse's line";
  int with_line = 0;
  double offset = 0;
  for (const ScanTrigger& t : triggers)
    if (t.exposure_line) ++with_line, offset = std::max(offset, std::abs(*t.exposure_line - t.line));
  std::string text = strprintf("frames paired with the pulses by timestamp (the frame camera streams; largest skew %.2f ms)",
                               max_frame_skew_ms());
  if (with_line == static_cast<int>(triggers.size()))
    return text + strprintf(", each at the scan line exposed at its own time (up to %.2f lines from its pulse's)", offset);
  return text + strprintf(": %d of %zu at the scan line exposed at their own time, the others at their pulse's line", with_line,
                          triggers.size());
}

int ScanDirectory::lost_lines() const {
  int n = 0;
  for (const ScanLoss& l : lost) n += l.lines;
  return n;
}

Status parse_scan_journal(const std::string& text, const std::string& source, ScanDirectory& s) {
  const detail::JournalText journal = detail::split_journal(text);
  s.chunks.clear(), s.lost.clear(), s.triggers.clear(), s.ended = false, s.end_status.clear();
  int next = 0;  // the first line not yet in a chunk or a lost record
  std::set<std::string> files;
  std::vector<ScanTrigger> triggers;
  for (size_t i = 0; i < journal.lines.size(); ++i) {
    const std::string where = source + " line " + std::to_string(i + 1);
    if (journal.lines[i].empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(journal.lines[i]);
    } catch (const nlohmann::json::exception& e) {
      return Error(ErrorCode::kParse, where + ": not valid JSON (" + e.what() + "); the scan's journal is damaged: "
                                              "cut the file before this line to keep the lines before it");
    }
    if (!j.is_object() || j.size() != 1 || !j.begin().value().is_object())
      return Error(ErrorCode::kParse, where + ": must be an object with one of chunk, trigger, lost, end (docs/session-format.md, "
                                              "\"Scans\")");
    if (s.ended)
      return Error(ErrorCode::kInvalidArgument, where + ": a record after the end line (the end line must be the last)");
    const std::string kind = j.begin().key();
    const nlohmann::json& o = j.begin().value();
    detail::JsonReader r = detail::JsonReader(where).at(kind);
    if (kind == "chunk") {
      ScanChunk c;
      c.file = r.string(o, "file");
      c.first_line = r.int32(o, "first_line");
      c.lines = r.int32(o, "lines");
      c.journal_line = static_cast<int>(i + 1);
      if (const auto* ts = r.array(o, "timestamps_ns", false)) {
        if (ts->size() != 2 || !(*ts)[0].is_number_integer() || !(*ts)[1].is_number_integer())
          r.fail("timestamps_ns", "must be [first, last]: the integer nanoseconds of the chunk's first and last line");
        else
          c.first_ns = (*ts)[0].get<int64_t>(), c.last_ns = (*ts)[1].get<int64_t>();
      }
      if (r.failed()) return r.error();
      if (Status st = check_relative_file_name(c.file, r.field("file")); !st) return st.error().with_context(where);
      if (c.lines < 1) r.fail("lines", "must be at least 1");
      else if (c.first_line < next)
        r.fail("first_line", strprintf("%d overlaps the lines already recorded (0..%d): chunks must follow each other", c.first_line, next - 1));
      else if (c.first_line > next)
        r.fail("first_line", strprintf("%d leaves lines %d..%d in no chunk and no lost record (a writer records every loss)",
                                       c.first_line, next, c.first_line - 1));
      else if (!files.insert(c.file).second)
        r.fail("file", "'" + c.file + "' is named by an earlier record");
      if (r.failed()) return r.error();
      next = c.end_line();
      s.chunks.push_back(c);
    } else if (kind == "lost") {
      ScanLoss l;
      l.first_line = r.int32(o, "first_line");
      l.lines = r.int32(o, "lines");
      l.cause = r.string(o, "cause");
      if (r.failed()) return r.error();
      if (l.lines < 1) r.fail("lines", "must be at least 1");
      else if (l.first_line != next)
        r.fail("first_line", strprintf("%d: a loss starts where the recorded lines end (%d)", l.first_line, next));
      if (r.failed()) return r.error();
      next += l.lines;
      s.lost.push_back(l);
    } else if (kind == "trigger") {
      ScanTrigger t;
      t.line = r.int32(o, "line");
      t.frame = r.string(o, "frame");
      t.timestamp_ns = r.integer(o, "timestamp_ns", false);
      if (o.contains("paired")) {
        const std::string paired = r.string(o, "paired");
        if (paired == "triggered") t.paired = ScanTrigger::Pairing::kTriggered;
        else if (paired == "timestamp") t.paired = ScanTrigger::Pairing::kTimestamp;
        else if (!r.failed()) r.fail("paired", "is '" + paired + "', must be triggered or timestamp (or absent: not recorded)");
      }
      if (o.contains("skew_ms")) t.skew_ms = r.number(o, "skew_ms");
      if (o.contains("exposure_line")) {
        t.exposure_line = r.number(o, "exposure_line");
        if (!r.failed() && !(*t.exposure_line >= 0))
          r.fail("exposure_line", strprintf("%g: the scan line at the frame's exposure must be >= 0 (fix it, or remove the field to "
                                            "use the trigger's line %d)", *t.exposure_line, t.line));
        else if (!r.failed() && t.paired != ScanTrigger::Pairing::kTimestamp)
          r.fail("exposure_line", "only a frame paired by timestamp (paired: timestamp) has one: remove the field, or set paired");
      }
      if (r.failed()) return r.error();
      if (Status st = check_relative_file_name(t.frame, r.field("frame")); !st) return st.error().with_context(where);
      if (t.line < 0) r.fail("line", "must be >= 0");
      else if (!triggers.empty() && t.line <= triggers.back().line)
        r.fail("line", strprintf("triggers must be in increasing line order (%d after %d)", t.line, triggers.back().line));
      else if (!files.insert(t.frame).second)
        r.fail("frame", "'" + t.frame + "' is named by an earlier record");
      if (r.failed()) return r.error();
      triggers.push_back(t);
    } else if (kind == "end") {
      const int lines = r.int32(o, "lines");
      s.end_status = r.string(o, "status");
      if (r.failed()) return r.error();
      if (lines != next)
        r.fail("lines", strprintf("%d, but the chunks and lost records before it cover %d lines", lines, next));
      if (r.failed()) return r.error();
      s.ended = true;
    } else {
      return Error(ErrorCode::kParse, where + ": unknown record '" + kind + "' (one of chunk, trigger, lost, end)");
    }
  }
  s.lines = next;
  if (journal.torn_tail)
    s.warnings.push_back(source + ": the last line is incomplete (a write interrupted by a crash); it is ignored");
  if (!s.ended)
    s.warnings.push_back(strprintf("%s: no end line: the recording was interrupted; the scan has the %d lines of its %zu completed chunks",
                                   source.c_str(), s.lines, s.chunks.size()));
  for (const ScanTrigger& t : triggers) {
    if (t.line < s.lines)
      s.triggers.push_back(t);
    else
      s.warnings.push_back(strprintf("%s: the frame at line %d is past the scan's last complete chunk (%d lines); it is left out",
                                     source.c_str(), t.line, s.lines));
  }
  if (s.lines < 2)
    return Error(ErrorCode::kInvalidArgument,
                 strprintf("%s: %d lines recorded: the recording stopped before its first chunk was complete (nothing to use; "
                           "delete the scan's directory)", source.c_str(), s.lines));
  return Status::ok();
}

Expected<ScanDirectory> load_scan_directory(const std::string& dir) {
  const std::string json_path = dir + "/scan.json";
  if (!std::filesystem::is_directory(dir))
    return Error(ErrorCode::kIo, dir + ": not a directory (a scan directory holds scan.json, the scan and frames/; "
                                       "docs/scan-format.md; lscal render --scan writes one)");
  auto text = read_file(json_path);
  if (!text) return text.error();
  auto s = parse_scan_json(*text, json_path);
  if (!s) return s.error();
  s->dir = dir;
  auto missing = [&](const std::string& field, const std::string& rel) -> Status {
    if (std::filesystem::is_regular_file(s->path(rel))) return Status::ok();
    return Error(ErrorCode::kIo, json_path + ": " + field + ": '" + rel + "' does not exist in " + dir +
                                     " (fix the name or copy the file there)");
  };
  if (s->recorded()) {
    const std::string journal_path = s->path(s->journal);
    auto journal = read_file(journal_path);
    if (!journal) return journal.error().with_context(json_path + ": scan.journal");
    if (Status st = parse_scan_journal(*journal, journal_path, *s); !st) return st.error();
    auto missing_in_journal = [&](const std::string& where, const std::string& field, const std::string& rel) -> Status {
      if (std::filesystem::is_regular_file(s->path(rel))) return Status::ok();
      return Error(ErrorCode::kIo, where + ": " + field + ": '" + rel + "' does not exist in " + dir +
                                       " (the scan is damaged: restore the file, or cut the journal before this line)");
    };
    for (const ScanChunk& c : s->chunks)
      if (Status st = missing_in_journal(journal_path + " line " + std::to_string(c.journal_line), "chunk.file", c.file); !st)
        return st.error();
    for (const ScanTrigger& t : s->triggers)
      if (Status st = missing_in_journal(journal_path, "trigger.frame", t.frame); !st) return st.error();
  } else {
    if (Status st = missing("scan.image", s->image); !st) return st.error();
    for (size_t i = 0; i < s->triggers.size(); ++i)
      if (Status st = missing("triggers[" + std::to_string(i) + "].frame", s->triggers[i].frame); !st) return st.error();
  }
  if (s->target == ScanTargetKind::kPattern) {
    if (Status st = missing("target.pattern", s->pattern_file); !st) return st.error();
    auto p = load_pattern(s->path(s->pattern_file));
    if (!p) return p.error();
    s->pattern = *p;
  }
  return s;
}

Expected<cv::Mat> read_scan_image(const ScanDirectory& scan) {
  const int want_depth = scan.significant_bits > 8 ? CV_16U : CV_8U;
  auto check = [&](const cv::Mat& m, const std::string& name, int rows, const std::string& said) -> Status {
    if (m.rows != rows || m.cols != scan.sensor_pixels)
      return Error(ErrorCode::kInvalidArgument,
                   strprintf("%s: %d lines x %d pixels, but %s %d lines x scan.sensor_pixels %d (fix scan.json or the image)",
                             name.c_str(), m.rows, m.cols, said.c_str(), rows, scan.sensor_pixels));
    if (m.depth() != want_depth)
      return Error(ErrorCode::kInvalidArgument,
                   strprintf("%s: a %d-bit image, but scan.json's scan.significant_bits %d needs %d-bit images", name.c_str(),
                             m.depth() == CV_16U ? 16 : 8, scan.significant_bits, want_depth == CV_16U ? 16 : 8));
    return Status::ok();
  };
  if (!scan.recorded()) {
    const std::string path = scan.path(scan.image);
    auto img = read_gray_image(path);
    if (!img) return img.error();
    if (img->rows != scan.lines || img->cols != scan.sensor_pixels)
      return Error(ErrorCode::kInvalidArgument,
                   strprintf("%s: %d lines x %d pixels, but scan.json says scan.lines %d, scan.sensor_pixels %d (fix scan.json or the image)",
                             path.c_str(), img->rows, img->cols, scan.lines, scan.sensor_pixels));
    return *img;
  }
  cv::Mat out = cv::Mat::zeros(scan.lines, scan.sensor_pixels, want_depth);
  for (const ScanChunk& c : scan.chunks) {
    const std::string path = scan.path(c.file);
    const std::string said = scan.path(scan.journal) + " line " + std::to_string(c.journal_line) + " says chunk.lines";
    auto img = read_gray_image(path);
    if (!img) return img.error().with_context(scan.path(scan.journal) + " line " + std::to_string(c.journal_line));
    if (Status st = check(*img, path, c.lines, said); !st) return st.error();
    img->copyTo(out.rowRange(c.first_line, c.end_line()));
  }
  return out;
}

}  // namespace lscal
