// A session's recorded scans (docs/session-format.md, "Scans"; session/scan_writer.h): the round
// trip bit for bit, the writer killed with SIGKILL mid-scan (every completed chunk loads), a full
// disk mid-scan (the scan ends cleanly, what was written loads), and one corruption at a time,
// each refused naming the file, the field and the fix. Images are random (512 px x 600 lines):
// the format is what is under test here; tests/cli/scan_commands_test.cc calibrates a recorded
// rendered scan.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/file_syscalls.h"
#include "session/session_json.h"
#include "lscal/calib/session/session.h"
#include "support/session_support.h"

namespace lscal {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

constexpr int kWidth = 512, kLines = 600, kChunk = 128;

RigFile scan_rig() {
  RigFile rig = testing::small_rig();
  rig.line_sensor_pixels = kWidth;
  return rig;
}

ScanDirectory scan_description() {
  ScanDirectory d;
  d.sensor_pixels = kWidth;
  d.significant_bits = 12;
  d.chunk_lines = kChunk;
  d.clock.kind = LineClock::Kind::kTime;
  d.clock.line_rate_hz = 5000;
  d.board = ChessboardTarget{9, 6, 0.01};
  return d;
}

// The scan: 12-bit random data, the same for a seed.
cv::Mat scan_lines(uint64_t seed = 5) {
  cv::Mat m(kLines, kWidth, CV_16UC1);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 4096);
  return m;
}

cv::Mat frame_image(const RigFile& rig, int line) {
  cv::Mat m(rig.frame_camera.height, rig.frame_camera.width, CV_8UC1);
  cv::RNG rng(static_cast<uint64_t>(line));
  rng.fill(m, cv::RNG::UNIFORM, 0, 255);
  return m;
}

int64_t line_ns(int line) { return 1'000'000'000LL + line * 200'000LL; }

// A frame paired by timestamp (a streaming frame camera): its skew and the line exposed at its time.
double skew_ms_of(int line) { return -2.5 + line * 0.01; }
double exposure_line_of(int line) { return line - 7.375 + line * 0.001; }

// Records the scan: chunks of kChunk lines, lines [300, 310) lost, a frame every 100 lines, added
// as a triggered scan's were before frames said how they were paired, or `by_timestamp`.
void record(SessionWriter& session, const std::string& id, const std::function<void(int)>& after_chunk = {},
            bool by_timestamp = false) {
  const RigFile rig = scan_rig();
  auto w = session.begin_scan(id, scan_description());
  ASSERT_TRUE(w.has_value()) << w.error().message;
  const cv::Mat all = scan_lines();
  int next_frame = 50;
  for (int first = 0; first < kLines;) {
    if (first == 300) {
      ASSERT_TRUE(w->add_lost(300, 10, "frame-id gap"));
      first = 310;
      continue;
    }
    const int end = std::min({kLines, first + kChunk, first < 300 ? 300 : kLines});
    for (; next_frame < end; next_frame += 100) {
      ScanTrigger t;
      t.line = next_frame;
      t.timestamp_ns = line_ns(next_frame);
      if (by_timestamp) {
        t.paired = ScanTrigger::Pairing::kTimestamp;
        t.skew_ms = skew_ms_of(next_frame);
        t.exposure_line = exposure_line_of(next_frame);
      }
      Status s = by_timestamp ? w->add_frame(t, frame_image(rig, next_frame)) : w->add_frame(next_frame, frame_image(rig, next_frame), line_ns(next_frame));
      ASSERT_TRUE(s) << s.error().message;
    }
    Status s = w->add_chunk(first, all.rowRange(first, end), line_ns(first), line_ns(end - 1));
    ASSERT_TRUE(s) << s.error().message;
    if (after_chunk) after_chunk(end);
    first = end;
  }
  ASSERT_TRUE(w->finish("complete"));
}

// One recorded session, shared: the tests that break it work on copies.
const fs::path& recorded_session() {
  static TempDir dir;
  static const fs::path session = [] {
    const fs::path p = dir.path() / "session";
    auto w = SessionWriter::create(p, {}, scan_rig(), Pattern::paper_simulation());
    EXPECT_TRUE(w.has_value()) << w.error().message;
    if (w) record(*w, "s001");
    return p;
  }();
  return session;
}

// The same scan with its frames paired by timestamp, in a session of its own.
const fs::path& streamed_session() {
  static TempDir dir;
  static const fs::path session = [] {
    const fs::path p = dir.path() / "session";
    auto w = SessionWriter::create(p, {}, scan_rig(), Pattern::paper_simulation());
    EXPECT_TRUE(w.has_value()) << w.error().message;
    if (w) record(*w, "s001", {}, true);
    return p;
  }();
  return session;
}

TEST(ScanRecord, FramesPairedByTimestampKeepTheirExposureLinesAndOlderScansLoadWithout) {
  auto s = load_session(streamed_session());
  ASSERT_TRUE(s.has_value()) << s.error().message;
  ASSERT_EQ(s->scans.size(), 1u);
  const ScanDirectory& scan = s->scans[0];
  ASSERT_EQ(scan.triggers.size(), 6u);
  EXPECT_EQ(scan.frame_pairing(), ScanTrigger::Pairing::kTimestamp);
  double largest = 0;
  for (const ScanTrigger& t : scan.triggers) {
    EXPECT_EQ(t.paired, ScanTrigger::Pairing::kTimestamp);
    EXPECT_DOUBLE_EQ(t.skew_ms, skew_ms_of(t.line));
    ASSERT_TRUE(t.exposure_line.has_value()) << "line " << t.line;
    EXPECT_DOUBLE_EQ(*t.exposure_line, exposure_line_of(t.line));
    EXPECT_DOUBLE_EQ(t.motion_line(), exposure_line_of(t.line));  // what the motion estimators take
    EXPECT_EQ(t.timestamp_ns, line_ns(t.line));
    largest = std::max(largest, std::abs(skew_ms_of(t.line)));
  }
  EXPECT_DOUBLE_EQ(scan.max_frame_skew_ms(), largest);
  EXPECT_NE(scan.frame_pairing_text().find("paired with the pulses by timestamp"), std::string::npos) << scan.frame_pairing_text();
  // A scan whose trigger lines do not say (recorded before the fields): the frames at their lines.
  auto old = load_session(recorded_session());
  ASSERT_TRUE(old.has_value()) << old.error().message;
  const ScanDirectory& before = old->scans.at(0);
  EXPECT_EQ(before.frame_pairing(), ScanTrigger::Pairing::kUnknown);
  EXPECT_EQ(before.max_frame_skew_ms(), 0.0);
  EXPECT_TRUE(before.frame_pairing_text().empty());
  for (const ScanTrigger& t : before.triggers) {
    EXPECT_FALSE(t.exposure_line.has_value());
    EXPECT_DOUBLE_EQ(t.motion_line(), t.line);
  }
}

TEST(ScanRecord, RoundTripKeepsEveryLineFrameTimestampAndLoss) {
  auto s = load_session(recorded_session());
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_TRUE(s->warnings.empty()) << s->warnings.front();
  ASSERT_EQ(s->scans.size(), 1u);
  const ScanDirectory& scan = s->scans[0];
  EXPECT_EQ(Session::scan_id(scan), "s001");
  EXPECT_TRUE(scan.recorded());
  EXPECT_TRUE(scan.ended);
  EXPECT_EQ(scan.end_status, "complete");
  EXPECT_EQ(scan.lines, kLines);
  EXPECT_EQ(scan.significant_bits, 12);
  EXPECT_EQ(scan.clock.line_rate_hz, 5000);
  ASSERT_EQ(scan.lost.size(), 1u);
  EXPECT_EQ(scan.lost[0].first_line, 300);
  EXPECT_EQ(scan.lost[0].lines, 10);
  EXPECT_EQ(scan.lost[0].cause, "frame-id gap");
  EXPECT_EQ(scan.lost_lines(), 10);
  ASSERT_EQ(scan.triggers.size(), 6u);
  for (size_t i = 0; i < scan.triggers.size(); ++i) {
    EXPECT_EQ(scan.triggers[i].line, 50 + 100 * static_cast<int>(i));
    EXPECT_EQ(scan.triggers[i].timestamp_ns, line_ns(scan.triggers[i].line));
  }
  EXPECT_EQ(scan.chunks.front().first_ns, line_ns(0));
  auto image = read_scan_image(scan);
  ASSERT_TRUE(image.has_value()) << image.error().message;
  cv::Mat want = scan_lines();
  want.rowRange(300, 310).setTo(0);
  EXPECT_EQ(cv::norm(*image, want, cv::NORM_INF), 0.0);
}

// Chunks stored without deflate (ScanWriter::set_chunk_compression(0), for line rates the encoder
// would not keep up with) read back bit for bit: 16-bit chunks of 128 lines span three stored
// blocks, an 8-bit odd-width image decodes through OpenCV unchanged; a level outside zlib's is refused.
TEST(ScanRecord, StoredChunksReadBackBitForBitAndOtherLevelsAreRefused) {
  TempDir dir;
  auto session = SessionWriter::create(dir.path() / "session", {}, scan_rig(), Pattern::paper_simulation());
  ASSERT_TRUE(session.has_value()) << session.error().message;
  auto w = session->begin_scan("s001", scan_description());
  ASSERT_TRUE(w.has_value()) << w.error().message;
  Status refused = w->set_chunk_compression(10);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("[0, 9]"), std::string::npos) << refused.error().message;
  ASSERT_TRUE(w->set_chunk_compression(0));
  const cv::Mat all = scan_lines(11);
  for (int first = 0; first < kLines; first += kChunk) {
    Status s = w->add_chunk(first, all.rowRange(first, std::min(kLines, first + kChunk)));
    ASSERT_TRUE(s) << s.error().message;
  }
  ASSERT_TRUE(w->finish("complete"));
  auto loaded = load_session(dir.path() / "session");
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  ASSERT_EQ(loaded->scans.size(), 1u);
  auto image = read_scan_image(loaded->scans[0]);
  ASSERT_TRUE(image.has_value()) << image.error().message;
  EXPECT_EQ(cv::norm(*image, all, cv::NORM_INF), 0.0);

  cv::Mat grey(37, 301, CV_8UC1);
  cv::RNG(3).fill(grey, cv::RNG::UNIFORM, 0, 256);
  auto png = detail::encode_png(grey, "grey", 0);
  ASSERT_TRUE(png.has_value()) << png.error().message;
  const std::vector<uchar> bytes(png->begin(), png->end());
  const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(decoded.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(decoded, grey, cv::NORM_INF), 0.0);
}

// The writer (a child process) is killed at instants spread over the scan; each time, the scan
// loads with at least every chunk whose add_chunk had returned (the child reports each through a
// pipe), bit for bit, says it was interrupted, and the session stays appendable.
TEST(ScanRecord, KilledMidScanKeepsEveryCompletedChunk) {
  for (int trial = 0; trial < 3; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    TempDir dir;
    const fs::path p = dir.path() / "session";
    ASSERT_TRUE(SessionWriter::create(p, {}, scan_rig(), Pattern::paper_simulation()).has_value());
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(fds[0]);
      auto w = SessionWriter::resume(p);
      if (!w) ::_exit(3);
      record(*w, "s001", [&](int end) {
        (void)!::write(fds[1], &end, sizeof end);
        if (end == kLines) ::pause();  // never the end line: the kill always interrupts the scan
      });
      ::_exit(0);
    }
    ::close(fds[1]);
    int done = 0, end = 0;
    // Kill after trial + 1 completed chunks, while the next is being written.
    for (int k = 0; k <= trial && ::read(fds[0], &end, sizeof end) == sizeof end; ++k) done = end;
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    ::close(fds[0]);
    ASSERT_GT(done, 0);
    auto s = load_session(p);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    ASSERT_EQ(s->scans.size(), 1u);
    const ScanDirectory& scan = s->scans[0];
    EXPECT_GE(scan.lines, done);
    EXPECT_FALSE(scan.ended);
    bool said = false;
    for (const auto& w : s->warnings) said |= w.find("recording was interrupted") != std::string::npos;
    EXPECT_TRUE(said);
    for (const ScanTrigger& t : scan.triggers) EXPECT_LT(t.line, scan.lines);
    auto image = read_scan_image(scan);
    ASSERT_TRUE(image.has_value()) << image.error().message;
    const cv::Mat want = scan_lines();
    EXPECT_EQ(cv::norm(image->rowRange(0, std::min(done, 300)), want.rowRange(0, std::min(done, 300)), cv::NORM_INF), 0.0);
    // Appendable: resume, and a new scan next to the interrupted one.
    auto w = SessionWriter::resume(p);
    ASSERT_TRUE(w.has_value()) << w.error().message;
    record(*w, "s002");
    auto again = load_session(p);
    ASSERT_TRUE(again.has_value()) << again.error().message;
    EXPECT_EQ(again->scans.size(), 2u);
  }
}

// The disk fills up after a byte budget: the chunk that does not fit fails with kNoSpace naming
// its file, leaves nothing behind, and the scan loads with the chunks before it.
int64_t g_budget = 0;
ssize_t budget_write(int fd, const void* data, size_t size) {
  if (static_cast<int64_t>(size) > g_budget) {
    errno = ENOSPC;
    return -1;
  }
  g_budget -= static_cast<int64_t>(size);
  return detail::real_file_syscalls().write(fd, data, size);
}

TEST(ScanRecord, FullDiskEndsTheScanCleanlyKeepingWhatWasWritten) {
  TempDir dir;
  const fs::path p = dir.path() / "session";
  auto session = SessionWriter::create(p, {}, scan_rig(), Pattern::paper_simulation());
  ASSERT_TRUE(session.has_value());
  auto w = session->begin_scan("s001", scan_description());
  ASSERT_TRUE(w.has_value()) << w.error().message;
  const cv::Mat all = scan_lines();
  ASSERT_TRUE(w->add_chunk(0, all.rowRange(0, kChunk)));
  Status failed;
  {
    detail::FileSyscalls table = detail::real_file_syscalls();
    table.write = budget_write;
    g_budget = 10;  // less than any line or file
    detail::ScopedFileSyscalls faulty(table);
    failed = w->add_chunk(kChunk, all.rowRange(kChunk, 2 * kChunk));
    const Status end = w->finish("failed: disk full");  // does not fit either
    EXPECT_FALSE(end);
  }
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().code, ErrorCode::kNoSpace) << failed.error().message;
  EXPECT_NE(failed.error().message.find("000000128.png"), std::string::npos) << failed.error().message;
  EXPECT_FALSE(fs::exists(p / "scans/s001/chunks/000000128.png"));
  auto s = load_session(p);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  ASSERT_EQ(s->scans.size(), 1u);
  EXPECT_EQ(s->scans[0].lines, kChunk);
  EXPECT_FALSE(s->scans[0].ended);
  // With room again, the writer goes on and ends the scan.
  ASSERT_TRUE(w->add_chunk(kChunk, all.rowRange(kChunk, 2 * kChunk)));
  ASSERT_TRUE(w->finish("stopped"));
  auto again = load_session(p);
  ASSERT_TRUE(again.has_value()) << again.error().message;
  EXPECT_EQ(again->scans[0].lines, 2 * kChunk);
  EXPECT_EQ(again->scans[0].end_status, "stopped");
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary | std::ios::trunc) << text; }

// Replaces the first `from` in the scan's journal (or another file) with `to`.
void edit(const fs::path& file, const std::string& from, const std::string& to) {
  std::string text = testing::read_file(file);
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " in " << file;
  text.replace(at, from.size(), to);
  write_text(file, text);
}

struct Corruption {
  std::string name;
  std::function<void(const fs::path& scan)> apply;
  std::vector<std::string> message;  // every part must be in the error (file, field, fix)
  bool loads = false;                // the session loads (with a warning) and the image read fails
  bool streamed = false;             // a copy of streamed_session() (frames paired by timestamp)
};

// One at a time, each on a fresh copy; in one test (one process, one recording: ctest runs each
// test in a process of its own, and the recording's fsyncs cost more than the checks).
void check_corruption(const Corruption& c) {
  SCOPED_TRACE(c.name);
  TempDir dir;
  const fs::path p = dir.path() / "session";
  fs::copy(c.streamed ? streamed_session() : recorded_session(), p, fs::copy_options::recursive);
  c.apply(p / "scans/s001");
  std::string message;
  auto s = load_session(p);
  if (c.loads) {
    ASSERT_TRUE(s.has_value()) << s.error().message;
    auto image = read_scan_image(s->scans.at(0));
    ASSERT_FALSE(image.has_value());
    message = image.error().message;
  } else {
    ASSERT_FALSE(s.has_value());
    message = s.error().message;
    // lscal calibrate's loading leaves the scan out, with the same reason, and keeps the poses.
    auto lenient = load_session(p, SessionLoadOptions{.check_images = false, .skip_bad_poses = true});
    ASSERT_TRUE(lenient.has_value()) << lenient.error().message;
    EXPECT_TRUE(lenient->scans.empty());
    ASSERT_FALSE(lenient->warnings.empty());
    EXPECT_NE(lenient->warnings.back().find("scan 's001' left out"), std::string::npos) << lenient->warnings.back();
  }
  for (const std::string& part : c.message) EXPECT_NE(message.find(part), std::string::npos) << part << "\nin: " << message;
}

TEST(ScanRecord, EachCorruptionIsRefusedNamingTheFileTheFieldAndTheFix) {
  for (const Corruption& c : std::vector<Corruption>{
        Corruption{"truncated_chunk",
                   [](const fs::path& d) {
                     const std::string bytes = testing::read_file(d / "chunks/000000128.png");
                     write_text(d / "chunks/000000128.png", bytes.substr(0, bytes.size() / 2));
                   },
                   {"chunks/000000128.png", "journal.jsonl line"},
                   true},
        Corruption{"chunk_of_another_width",
                   [](const fs::path& d) {
                     write_text(d / "chunks/000000000.png", testing::read_file(d / "frames/line_000050.png"));
                   },
                   {"chunks/000000000.png", "chunk.lines 128 lines x scan.sensor_pixels 512", "fix scan.json or the image"},
                   true},
        Corruption{"missing_chunk", [](const fs::path& d) { fs::remove(d / "chunks/000000256.png"); },
                   {"journal.jsonl line", "chunk.file: 'chunks/000000256.png' does not exist", "restore the file, or cut the journal"}},
        Corruption{"missing_frame", [](const fs::path& d) { fs::remove(d / "frames/line_000150.png"); },
                   {"journal.jsonl", "trigger.frame: 'frames/line_000150.png' does not exist"}},
        Corruption{"overlapping_chunk", [](const fs::path& d) { edit(d / "journal.jsonl", "\"first_line\":128", "\"first_line\":100"); },
                   {"journal.jsonl line", "chunk.first_line: 100 overlaps the lines already recorded (0..127)"}},
        Corruption{"gap_without_loss", [](const fs::path& d) { edit(d / "journal.jsonl", "\"cause\":\"frame-id gap\",\"first_line\":300,\"lines\":10", "\"cause\":\"frame-id gap\",\"first_line\":300,\"lines\":5"); },
                   {"journal.jsonl line", "chunk.first_line: 310 leaves lines 305..309 in no chunk and no lost record"}},
        Corruption{"triggers_out_of_order", [](const fs::path& d) { edit(d / "journal.jsonl", "\"line\":250", "\"line\":120"); },
                   {"journal.jsonl line", "trigger.line: triggers must be in increasing line order (120 after 150)"}},
        Corruption{"end_disagrees", [](const fs::path& d) { edit(d / "journal.jsonl", "\"end\":{\"lines\":600", "\"end\":{\"lines\":700"); },
                   {"journal.jsonl line", "end.lines: 700, but the chunks and lost records before it cover 600 lines"}},
        Corruption{"unknown_record", [](const fs::path& d) { edit(d / "journal.jsonl", "{\"lost\":", "{\"lots\":"); },
                   {"journal.jsonl line", "unknown record 'lots' (one of chunk, trigger, lost, end)"}},
        Corruption{"bad_json_line", [](const fs::path& d) { edit(d / "journal.jsonl", "{\"chunk\":{", "{\"chunk\":{{"); },
                   {"journal.jsonl line 2", "not valid JSON", "cut the file before this line"}},
        Corruption{"path_traversal", [](const fs::path& d) { edit(d / "journal.jsonl", "chunks/000000000.png", "../../rig.yaml"); },
                   {"journal.jsonl line 2", "chunk.file", "leaves the session directory"}},
        Corruption{"newer_format", [](const fs::path& d) { edit(d / "scan.json", "\"format_version\": 2", "\"format_version\": 9"); },
                   {"scan.json: format_version: 9 is not supported", "upgrade"}},
        Corruption{"image_field_in_recorded_scan", [](const fs::path& d) { edit(d / "scan.json", "\"journal\":", "\"image\": \"scan.png\", \"journal\":"); },
                   {"scan.json: scan.image: a recorded scan (scan.journal) has its lines in the journal's chunks: remove this field"}},
        Corruption{"exposure_line_not_a_number",
                   [](const fs::path& d) { edit(d / "journal.jsonl", "\"exposure_line\":142.", "\"exposure_line\":\"142\",\"x\":142."); },
                   {"journal.jsonl line", "trigger.exposure_line", "number"},
                   false,
                   true},
        Corruption{"exposure_line_negative", [](const fs::path& d) { edit(d / "journal.jsonl", "\"exposure_line\":142.", "\"exposure_line\":-142."); },
                   {"journal.jsonl line", "trigger.exposure_line: -142", "must be >= 0", "remove the field to use the trigger's line 150"},
                   false,
                   true},
        Corruption{"exposure_line_of_a_triggered_frame", [](const fs::path& d) { edit(d / "journal.jsonl", "\"paired\":\"timestamp\"", "\"paired\":\"triggered\""); },
                   {"journal.jsonl line", "trigger.exposure_line: only a frame paired by timestamp", "remove the field"},
                   false,
                   true},
        Corruption{"unknown_pairing", [](const fs::path& d) { edit(d / "journal.jsonl", "\"paired\":\"timestamp\"", "\"paired\":\"nearest\""); },
                   {"journal.jsonl line", "trigger.paired: is 'nearest', must be triggered or timestamp"},
                   false,
                   true},
        Corruption{"sensor_of_another_rig", [](const fs::path& d) { edit(d / "scan.json", "\"sensor_pixels\": 512", "\"sensor_pixels\": 256"); },
                   {"scan.json: scan.sensor_pixels: 256", "line_camera.sensor_pixels 512"}}})
    check_corruption(c);
}

// A torn last journal line (a crash mid-append) is no corruption: ignored, with a warning.
TEST(ScanRecord, TornLastJournalLineIsIgnoredWithAWarning) {
  TempDir dir;
  const fs::path p = dir.path() / "session";
  fs::copy(recorded_session(), p, fs::copy_options::recursive);
  std::string journal = testing::read_file(p / "scans/s001/journal.jsonl");
  write_text(p / "scans/s001/journal.jsonl", journal + "{\"chunk\":{\"file\":\"chunks/0000");
  auto s = load_session(p);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  ASSERT_EQ(s->scans.size(), 1u);
  EXPECT_EQ(s->scans[0].lines, kLines);
  bool torn = false;
  for (const auto& w : s->warnings) torn |= w.find("the last line is incomplete") != std::string::npos;
  EXPECT_TRUE(torn);
}

}  // namespace
}  // namespace lscal
