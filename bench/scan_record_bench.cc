// Scan acquisition on the simulated rig (acquire/scan_recorder.h): a long scan streamed by the
// simulated line camera at a requested line rate into a recorded scan on disk, frames triggered
// over the in-memory GPIO. Prints the line rate achieved, the lines lost by cause, the ring's peak,
// resident memory before and after (flat: the ring bounds it), and CPU per line.
//   lscal_scan_record_bench [LINES] [LINE_RATE_HZ] [CHUNK_LINES] [RING_CHUNKS] [OUT_DIR]
// (defaults 100000 lines, 20000 lines/s, 1024-line chunks, 8 chunks, $TMPDIR). The content is a
// rendered 800-pixel scan of a chessboard (600 lines) served over and over.
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scan_recorder.h"
#include "lscal/acquire/scene_renderer.h"
#include "lscal/calib/session/scan_writer.h"
#include "lscal/calib/simulate/render_scan.h"

namespace {

using namespace lscal;
using namespace lscal::acquire;

// The rendered scan's rows, over and over (every buffer different content, as a real belt).
class LoopingConveyor final : public SceneRenderer {
 public:
  explicit LoopingConveyor(RenderedScan scan) : scan_(std::move(scan)) {}
  Expected<cv::Mat> render_line(const Rigid3d&, int lines) override { return *moving_lines(1, lines); }
  Expected<cv::Mat> render_frame(const Rigid3d&) override { return scan_.frames.front().image.clone(); }
  std::optional<Expected<cv::Mat>> moving_lines(uint64_t sequence, int lines) override {
    cv::Mat out(lines, scan_.image.cols, scan_.image.type());
    for (int r = 0; r < lines; ++r)
      scan_.image.row(static_cast<int>(((sequence - 1) * static_cast<uint64_t>(lines) + r) % scan_.image.rows)).copyTo(out.row(r));
    return Expected<cv::Mat>(std::move(out));
  }
  std::optional<Expected<cv::Mat>> moving_frame(uint64_t k) override {
    return Expected<cv::Mat>(scan_.frames[(k - 1) % scan_.frames.size()].image.clone());
  }

 private:
  const RenderedScan scan_;
};

long rss_kb() {
  std::ifstream in("/proc/self/status");
  std::string key;
  long value = 0;
  while (in >> key) {
    if (key == "VmRSS:") {
      in >> value;
      return value;
    }
    in.ignore(1 << 20, '\n');
  }
  return -1;
}

double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

BackendSpec spec(const std::string& role, const std::string& backend, std::map<std::string, std::string> settings = {}) {
  return {role, backend, Settings(role + " (" + backend + ")", std::move(settings))};
}

}  // namespace

int main(int argc, char** argv) {
  const int lines = argc > 1 ? std::atoi(argv[1]) : 100000;
  const double rate = argc > 2 ? std::atof(argv[2]) : 20000;
  const int chunk = argc > 3 ? std::atoi(argv[3]) : 1024;
  const int ring = argc > 4 ? std::atoi(argv[4]) : 8;
  const char* tmp = std::getenv("TMPDIR");
  const std::filesystem::path out = argc > 5 ? argv[5] : std::filesystem::path(tmp ? tmp : "/tmp") / "lscal_scan_record_bench";
  constexpr int kPerBuffer = 64;

  const ScanScene scene = small_scan_scene(ScanTargetKind::kChessboard, 600);
  auto rendered = render_scan(scene);
  if (!rendered) return std::fprintf(stderr, "render: %s\n", rendered.error().message.c_str()), 1;
  BackendContext context;
  context.renderer = std::make_shared<LoopingConveyor>(std::move(*rendered));
  context.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
  context.gpio = std::make_shared<InMemoryGpioChip>();
  auto line = make_line_scan_camera(spec("line_camera", "simulated", {{"latency_ms", "1"}}), context);
  auto frame = make_frame_camera(spec("frame_camera", "simulated"), context);
  auto trigger = make_trigger_output(spec("trigger", "in_memory", {{"pulse_width_us", "20"}}), context);
  if (!line || !frame || !trigger) return std::fprintf(stderr, "devices\n"), 1;
  LineScanConfig lc;
  lc.width = scene.geometry.intrinsics.sensor_pixels;
  lc.lines_per_capture = kPerBuffer;
  lc.trigger = TriggerSource::kFreeRunning;
  lc.frame_rate_hz = rate / kPerBuffer;
  FrameCameraConfig fc;
  fc.width = scene.frame_camera.width;
  fc.height = scene.frame_camera.height;
  fc.external_trigger = true;
  if (!(*line)->open() || !(*line)->configure(lc) || !(*frame)->open() || !(*frame)->configure(fc) || !(*trigger)->open())
    return std::fprintf(stderr, "configure\n"), 1;
  std::filesystem::remove_all(out);
  ScanDirectory d;
  d.sensor_pixels = lc.width;
  d.clock = scene.clock;
  d.board = scene.board;
  d.chunk_lines = chunk;
  auto writer = ScanWriter::create(out, d);
  if (!writer) return std::fprintf(stderr, "%s\n", writer.error().message.c_str()), 1;
  ScanRecordOptions o;
  o.lines = lines;
  o.trigger_every = 1000;
  o.first_trigger = 500;
  o.chunk_lines = chunk;
  o.ring_chunks = static_cast<size_t>(ring);
  const long rss0 = rss_kb();
  const double cpu0 = cpu_s();
  auto r = record_scan(**line, **frame, **trigger, *writer, o);
  const double cpu = cpu_s() - cpu0;
  if (!r) return std::fprintf(stderr, "%s\n", r.error().message.c_str()), 1;
  std::printf("scan %d lines of %d px at %.0f lines/s requested, %d-line buffers, %d-line chunks, ring %d: %s\n", r->lines, lc.width, rate,
              kPerBuffer, chunk, ring, r->status.c_str());
  std::printf("  %.0f lines/s achieved over %.2f s; recorded %d, lost %d; frames %d (%d missing); ring peak %zu\n",
              r->lines / r->seconds, r->seconds, r->recorded_lines, r->lost_lines(), r->frames, r->frames_missing, r->peak_ring);
  for (const auto& l : r->losses) std::printf("  lost lines %d..%d: %s\n", l.first_line, l.first_line + l.lines - 1, l.cause.c_str());
  std::printf("  RSS %ld kB before, %ld kB after; CPU %.2f us per line (all threads, simulator included)\n", rss0, rss_kb(),
              1e6 * cpu / std::max(1, r->lines));
  std::filesystem::remove_all(out);
  return 0;
}
