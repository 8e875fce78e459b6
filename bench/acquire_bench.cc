// Acquisition throughput and latency against Aravis's fake GigE camera (one
// arv-fake-gv-camera-0.8 process for the whole run), inside a private network namespace: run it
// through bench/run_acquire_bench.sh, which does the `unshare -n`.
//
//  BM_AravisRecordVsArvCameraTest/<lines>: arv-camera-test-0.8 alone, then the lscal Aravis
//    backend free running with every capture recorded to a file by CaptureRecorder (its own
//    thread; fsync + rename at the end), then arv-camera-test-0.8 again, three times over;
//    counters: both rates, their ratio (target >= 0.95; also min and median of the rounds), lost buffers.
//  BM_TriggerToPair: software trigger -> stereo pair (Aravis line capture + simulated free-running
//    frame camera): median and p99 of the latency.
#include <fcntl.h>
#include <sys/resource.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "lscal/acquire/capture_recorder.h"
#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scene_renderer.h"
#include "lscal/acquire/stereo_capture.h"

namespace lscal::acquire {
namespace {

constexpr double kSeconds = 4.0;

BackendSpec spec(const std::string& role, const std::string& backend, std::map<std::string, std::string> s) {
  return {role, backend, Settings(role + " (" + backend + ")", std::move(s))};
}

// arv-camera-test-0.8 for kSeconds: completed buffers per second and failures.
struct ToolRun {
  double fps = 0;
  long failures = -1;
  double cpu_ms_per_frame = 0;  // the tool process's user + system time per completed buffer
};

// User + system CPU time of this process (RUSAGE_SELF, all threads) or of its reaped children, ms.
double cpu_ms(int who) {
  rusage u{};
  getrusage(who, &u);
  return 1e3 * (static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec)) +
         1e-3 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
ToolRun run_arv_camera_test(int lines) {
  const std::string cmd = "arv-camera-test-0.8 -n 127.0.0.1 -w 2048 -h " + std::to_string(lines) +
                          " -f 1000 --duration=" + std::to_string(static_cast<int>(kSeconds)) + " 2>&1";
  ToolRun r;
  const double cpu0 = cpu_ms(RUSAGE_CHILDREN);
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 512> line{};
  long completed = -1;
  while (fgets(line.data(), line.size(), p) != nullptr) {
    long v = 0;
    if (std::sscanf(line.data(), "n_completed_buffers = %ld", &v) == 1) completed = v;
    if (std::sscanf(line.data(), "n_failures = %ld", &v) == 1) r.failures = v;
  }
  pclose(p);
  if (completed >= 0) r.fps = static_cast<double>(completed) / kSeconds;
  if (completed > 0) r.cpu_ms_per_frame = (cpu_ms(RUSAGE_CHILDREN) - cpu0) / static_cast<double>(completed);
  return r;
}

struct BackendRun {
  double fps = 0;
  uint64_t lost = 0;  // failed buffers + gaps in the frame ids + queue overflows + refused by the recorder
  uint64_t failed = 0, overflowed = 0, id_gaps = 0, refused = 0, direct_writes = 0;
  double written_mib = 0;
  double cpu_ms_per_frame = 0;  // this process (receive, stream, consumer and writer threads) per capture
  bool ok = false;
};
// The consumer takes each capture and hands it to a CaptureRecorder, which writes it on its own
// thread (O_DIRECT for the page-aligned pooled images) and fsyncs + renames at the end.
BackendRun run_backend_recording(int lines) {
  BackendRun r;
  const double cpu0 = cpu_ms(RUSAGE_SELF);
  auto cam = make_line_scan_camera(spec("line_camera", "aravis", {{"address", "127.0.0.1"}}));
  if (!cam || !(*cam)->open()) return r;
  LineScanConfig c;
  c.width = 2048;
  c.lines_per_capture = lines;
  c.trigger = TriggerSource::kFreeRunning;
  c.frame_rate_hz = 1000;
  c.buffer_count = 32;
  if (!(*cam)->configure(c) || !(*cam)->start()) return r;
  const auto path = std::filesystem::temp_directory_path() / ("lscal_bench_" + std::to_string(getpid()) + ".raw");
  auto recorder = CaptureRecorder::open(path);
  if (!recorder) return r;
  uint64_t good = 0, gaps = 0, last_seq = 0, refused = 0;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(kSeconds)) {
    auto cap = (*cam)->next_capture(std::chrono::milliseconds(500));
    if (!cap || !cap->ok()) continue;
    if (good > 0 && cap->sequence > last_seq + 1) gaps += cap->sequence - last_seq - 1;
    last_seq = cap->sequence;
    if ((*recorder)->record(*cap)) ++good;
    else ++refused;
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Counted over the measured interval only: buffers that pile up after it are not losses.
  const CaptureStats st = (*cam)->stats();
  (void)(*cam)->close();
  const Status finished = (*recorder)->finish();
  const RecorderStats rs = (*recorder)->stats();
  if (rs.recorded > 0) r.cpu_ms_per_frame = (cpu_ms(RUSAGE_SELF) - cpu0) / static_cast<double>(rs.recorded);
  std::filesystem::remove(path);
  r.ok = static_cast<bool>(finished);
  r.fps = static_cast<double>(good) / elapsed;
  r.failed = st.failed();
  r.overflowed = st.overflowed;
  r.id_gaps = gaps;
  r.refused = refused;
  r.direct_writes = rs.direct_writes;
  r.lost = st.failed() + st.overflowed + gaps + refused;
  r.written_mib = static_cast<double>(rs.bytes) / (1024.0 * 1024.0);
  return r;
}

// kRounds alternations tool, lscal, tool, ..., tool: each lscal run is compared with the mean of
// the tool runs just before and after it, as the fake camera's rate drifts with the machine's load.
constexpr int kRounds = 3;

void BM_AravisRecordVsArvCameraTest(benchmark::State& state) {
  const int lines = static_cast<int>(state.range(0));
  for (auto _ : state) {
    std::vector<double> ratios;
    double tool_sum = 0, ours_sum = 0, mib = 0, tool_cpu = 0, ours_cpu = 0;
    uint64_t lost = 0, failed = 0, overflowed = 0, gaps = 0, refused = 0, direct = 0;
    long tool_failures = 0;
    ToolRun before = run_arv_camera_test(lines);
    tool_failures += std::max(before.failures, 0L);
    for (int round = 0; round < kRounds; ++round) {
      const BackendRun ours = run_backend_recording(lines);
      const ToolRun after = run_arv_camera_test(lines);
      tool_failures += std::max(after.failures, 0L);
      const double tool_fps = 0.5 * (before.fps + after.fps);
      ratios.push_back(tool_fps > 0 ? ours.fps / tool_fps : 0.0);
      std::printf("  round %d: arv-camera-test %.1f fps (%.2f ms CPU/frame), lscal recording %.1f fps (%.2f ms CPU/frame), "
                  "ratio %.3f, lost %llu%s\n",
                  round + 1, tool_fps, after.cpu_ms_per_frame, ours.fps, ours.cpu_ms_per_frame, ratios.back(),
                  static_cast<unsigned long long>(ours.lost), ours.ok ? "" : " (recording failed)");
      tool_cpu += after.cpu_ms_per_frame;
      ours_cpu += ours.cpu_ms_per_frame;
      tool_sum += tool_fps;
      ours_sum += ours.fps;
      lost += ours.lost;
      failed += ours.failed;
      overflowed += ours.overflowed;
      gaps += ours.id_gaps;
      refused += ours.refused;
      direct += ours.direct_writes;
      mib += ours.written_mib;
      before = after;
    }
    std::sort(ratios.begin(), ratios.end());
    state.counters["arv_camera_test_fps"] = tool_sum / kRounds;
    state.counters["lscal_record_fps"] = ours_sum / kRounds;
    state.counters["ratio"] = tool_sum > 0 ? ours_sum / tool_sum : 0.0;
    state.counters["ratio_min"] = ratios.front();
    state.counters["ratio_median"] = ratios[ratios.size() / 2];
    state.counters["lscal_lost"] = static_cast<double>(lost);
    state.counters["lscal_failed"] = static_cast<double>(failed);
    state.counters["lscal_overflowed"] = static_cast<double>(overflowed);
    state.counters["lscal_id_gaps"] = static_cast<double>(gaps);
    state.counters["lscal_refused"] = static_cast<double>(refused);
    state.counters["direct_writes"] = static_cast<double>(direct);
    state.counters["tool_failures"] = static_cast<double>(tool_failures);
    state.counters["written_MiB"] = mib;
    state.counters["tool_cpu_ms_per_frame"] = tool_cpu / kRounds;
    state.counters["lscal_cpu_ms_per_frame"] = ours_cpu / kRounds;
  }
}
BENCHMARK(BM_AravisRecordVsArvCameraTest)->Arg(64)->Arg(1024)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

class FlatRenderer : public SceneRenderer {
 public:
  Expected<cv::Mat> render_line(const Rigid3d&, int lines) override { return cv::Mat(lines, 2048, CV_8UC1, cv::Scalar(0)); }
  Expected<cv::Mat> render_frame(const Rigid3d&) override { return cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)); }
};

void BM_TriggerToPair(benchmark::State& state) {
  BackendContext ctx;
  ctx.renderer = std::make_shared<FlatRenderer>();
  ctx.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
  auto line = make_line_scan_camera(spec("line_camera", "aravis", {{"address", "127.0.0.1"}}));
  auto frame = make_frame_camera(spec("frame_camera", "simulated", {}), ctx);
  if (!line || !frame || !(*line)->open() || !(*frame)->open()) {
    state.SkipWithError("cannot open the cameras");
    return;
  }
  LineScanConfig lc;
  lc.width = 2048;
  lc.lines_per_capture = static_cast<int>(state.range(0));
  FrameCameraConfig fc;
  fc.frame_rate_hz = 100;
  if (!(*line)->configure(lc) || !(*frame)->configure(fc) || !(*line)->start() || !(*frame)->start()) {
    state.SkipWithError("cannot start the cameras");
    return;
  }
  StereoCaptureOptions o;
  o.frame_sync = FrameSync::kFreeRunningNearest;
  o.max_free_running_skew = std::chrono::milliseconds(6);
  StereoCapture stereo(**line, **frame, nullptr, o);
  std::vector<double> ms;
  int failed = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto pair = stereo.capture();
    const double dt = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (pair) ms.push_back(dt);
    else ++failed;
  }
  std::sort(ms.begin(), ms.end());
  if (!ms.empty()) {
    state.counters["median_ms"] = ms[ms.size() / 2];
    state.counters["p99_ms"] = ms[std::min(ms.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(ms.size())))];
    state.counters["max_ms"] = ms.back();
  }
  state.counters["pairs"] = static_cast<double>(ms.size());
  state.counters["failed"] = failed;
}
BENCHMARK(BM_TriggerToPair)->Arg(64)->Iterations(300)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace lscal::acquire

int main(int argc, char** argv) {
  const char* in = std::getenv("LSCAL_IN_NETNS");
  if (in == nullptr || std::string(in) != "1") {
    std::fprintf(stderr, "run this through bench/run_acquire_bench.sh (it needs a private network namespace)\n");
    return 2;
  }
  // One fake camera for the whole run.
  const pid_t fake = fork();
  if (fake == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execlp("arv-fake-gv-camera-0.8", "arv-fake-gv-camera-0.8", "-i", "127.0.0.1", static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  kill(fake, SIGTERM);
  waitpid(fake, nullptr, 0);
  return 0;
}
