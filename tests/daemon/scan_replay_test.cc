// Replay of a session's recorded scans (session_work.h replay_scan, as lscalctl replay runs it):
// through RigDevices::record_scan and acquire's record_scan with the replay cameras of
// acquire/scan_replay.h, the replayed scan is the recorded one byte for byte: its chunks (lines,
// pixels, first and last times), its frames at their trigger lines (pixels, times), its lost ranges
// with their causes. The scans here are what a rig records (buffers of the session's
// lines_per_capture, chunks split where the recorder splits them, losses of whole buffers, a frame
// that did not come) with random pixels: the replay is under test, not the measurement;
// tests/daemon/lscald_test.cc replays a scan the daemon recorded and calibrates both.
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "lscal/calib/session/session.h"
#include "lscal/daemon/session_work.h"
#include "scan_compare.h"
#include "support/session_support.h"

namespace lscal::daemon {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 512;

RigFile scan_rig() {
  RigFile rig = lscal::testing::small_rig();
  rig.line_sensor_pixels = kWidth;
  return rig;
}

cv::Mat random_image(int rows, int cols, int type, uint64_t seed, int top) {
  cv::Mat m(rows, cols, type);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, top);
  return m;
}

int64_t line_ns(int line) { return 7'000'000'000LL + line * 200'000LL; }  // 5000 lines/s

struct Loss {
  int first, lines;
  const char* cause;
};

// A recorded scan of `lines` lines as record_scan writes one: a chunk ends after chunk_lines lines
// or at a loss; each chunk's times are its first and last buffer's (`per_buffer` lines each); a
// frame at each of `frames`.
fs::path record_session(const fs::path& dir, int lines, int per_buffer, int chunk_lines, int bits, const std::vector<Loss>& losses,
                        const std::vector<int>& frames, const LineClock& clock = {LineClock::Kind::kTime, 5000, 0, 1}) {
  SessionManifest m;
  m.capture.lines_per_capture = per_buffer;
  m.capture.line_width_px = kWidth;
  const RigFile rig = scan_rig();
  auto session = SessionWriter::create(dir, m, rig, Pattern::paper_simulation());
  EXPECT_TRUE(session.has_value()) << session.error().message;
  ScanDirectory d;
  d.sensor_pixels = kWidth;
  d.significant_bits = bits;
  d.clock = clock;
  d.board = ChessboardTarget{9, 6, 0.02};
  auto w = session->begin_scan("s001", d);
  EXPECT_TRUE(w.has_value()) << w.error().message;
  const cv::Mat all = random_image(lines, kWidth, bits == 8 ? CV_8UC1 : CV_16UC1, 11, bits == 8 ? 256 : 1 << bits);
  size_t loss = 0, frame = 0;
  for (int first = 0; first < lines;) {
    for (; frame < frames.size() && frames[frame] < first + chunk_lines; ++frame)
      EXPECT_TRUE(w->add_frame(frames[frame], random_image(rig.frame_camera.height, rig.frame_camera.width, CV_8UC1, frames[frame], 256),
                               line_ns(frames[frame]) + 1234));
    if (loss < losses.size() && losses[loss].first == first) {
      EXPECT_TRUE(w->add_lost(first, losses[loss].lines, losses[loss].cause));
      first += losses[loss++].lines;
      continue;
    }
    const int end = std::min({lines, first + chunk_lines, loss < losses.size() ? losses[loss].first : lines});
    EXPECT_TRUE(w->add_chunk(first, all.rowRange(first, end), line_ns(first), line_ns(end - per_buffer)));
    first = end;
  }
  EXPECT_TRUE(w->finish("complete"));
  return dir;
}

// Replays the session's scan into a new session; returns both scans as loaded.
std::pair<ScanDirectory, ScanDirectory> replay(const fs::path& recorded, const fs::path& replayed) {
  auto session = load_session(recorded);
  EXPECT_TRUE(session.has_value()) << session.error().message;
  if (!session || session->scans.size() != 1) return {};
  auto target = SessionWriter::create(replayed, session->manifest, session->rig, session->pattern);
  EXPECT_TRUE(target.has_value()) << target.error().message;
  Status s = replay_scan(*session, session->scans[0], *target, DaemonConfig{});
  EXPECT_TRUE(s) << s.error().message;
  auto again = load_session(replayed);
  EXPECT_TRUE(again.has_value()) << again.error().message;
  if (!again || again->scans.size() != 1) return {};
  return {session->scans[0], again->scans[0]};
}

// 12-bit, buffers of 8 lines, chunks of 128: lines lost to missing packets (failed buffers) and to
// a frame-id gap (buffers that never came), a frame that did not come (line 250).
TEST(ScanReplay, AReplayedScanIsTheRecordedOneByteForByte) {
  lscal::testing::TempDir tmp;
  const fs::path recorded = record_session(tmp.path() / "rec", 640, 8, 128, 12, {{200, 16, "missing packets"}, {400, 24, "frame-id gap"}},
                                           {50, 150, 350, 450, 550});
  const auto [a, b] = replay(recorded, tmp.path() / "rec-replay");
  ASSERT_EQ(a.chunks.size(), 6u);  // from 0, 128, (lost) 216, 344, (lost) 424, 552
  ASSERT_EQ(a.lost.size(), 2u);
  lscal::testing::expect_same_scan(a, b);
  EXPECT_EQ(b.end_status, "complete");
  auto ia = read_scan_image(a), ib = read_scan_image(b);
  ASSERT_TRUE(ia && ib);
  EXPECT_EQ(cv::norm(*ia, *ib, cv::NORM_INF), 0.0);
}

// A scan whose chunks are not whole buffers of the session's 16 lines (600 lines in chunks of 256,
// as `lscal render --scan` output copied into a session), frames that do not fit the config's
// trigger lines (100, 300, 500: every 200 from 100), and a loss of the host's own (the ring was
// full): it replays in buffers of 8 lines with the same chunks and frames; the host's loss comes
// back over the same lines as a frame-id gap (the replayed stream skips them: the one cause a
// replay cannot make again, scan_replay.h).
TEST(ScanReplay, ChunksOfNoWholeBufferAndAHostLossReplayAtTheirLines) {
  lscal::testing::TempDir tmp;
  const char* kRingFull = "ring full (the disk fell behind the stream)";
  const fs::path recorded = record_session(tmp.path() / "rec", 600, 16, 256, 8, {{256, 256, kRingFull}}, {100, 300, 500});
  auto [a, b] = replay(recorded, tmp.path() / "rec-replay");
  ASSERT_EQ(a.chunks.size(), 2u);
  ASSERT_EQ(b.lost.size(), 1u);
  EXPECT_EQ(b.lost[0].cause, "frame-id gap");
  a.lost[0].cause = b.lost[0].cause;
  lscal::testing::expect_same_scan(a, b);
}

// An encoder scan (lscald's scan.line_clock encoder): replay_scan configures the replay line
// camera with the recorded clock (LineStart, the recording's divider and travel per pulse), the
// recorded line times standing in for the encoder's pulses; the replay is the recording.
TEST(ScanReplay, AnEncoderScanReplaysWithItsRecordedClock) {
  lscal::testing::TempDir tmp;
  LineClock encoder;
  encoder.kind = LineClock::Kind::kEncoder;
  encoder.metres_per_tick = 200e-6;
  encoder.encoder_divider = 2;
  const fs::path recorded = record_session(tmp.path() / "rec", 384, 8, 128, 8, {{200, 16, "missing packets"}}, {50, 150, 250, 350}, encoder);
  const auto [a, b] = replay(recorded, tmp.path() / "rec-replay");
  EXPECT_EQ(b.clock.kind, LineClock::Kind::kEncoder);
  EXPECT_EQ(b.clock.encoder_divider, 2);
  EXPECT_DOUBLE_EQ(b.clock.metres_per_tick, 200e-6);
  lscal::testing::expect_same_scan(a, b);
  auto ia = read_scan_image(a), ib = read_scan_image(b);
  ASSERT_TRUE(ia && ib);
  EXPECT_EQ(cv::norm(*ia, *ib, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace lscal::daemon
