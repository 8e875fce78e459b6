// Acquisition throughput and latency against Aravis's fake GigE camera (one
// arv-fake-gv-camera-0.8 process for the whole run), inside a private network namespace: run it
// through bench/run_acquire_bench.sh, which does the `unshare -n`.
//
//  BM_AravisRecordVsArvCameraTest/<lines>: arv-camera-test-0.8 alone, then the lscal Aravis
//    backend free running with every capture appended to a file (fsync at the end), then
//    arv-camera-test-0.8 again; counters: both rates, their ratio (target >= 0.95), lost buffers.
//  BM_TriggerToPair: software trigger -> stereo pair (Aravis line capture + simulated free-running
//    frame camera): median and p99 of the latency.
#include <fcntl.h>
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
};
ToolRun run_arv_camera_test(int lines) {
  const std::string cmd = "arv-camera-test-0.8 -n 127.0.0.1 -w 2048 -h " + std::to_string(lines) +
                          " -f 1000 --duration=" + std::to_string(static_cast<int>(kSeconds)) + " 2>&1";
  ToolRun r;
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
  return r;
}

struct BackendRun {
  double fps = 0;
  uint64_t lost = 0;  // failed buffers + gaps in the frame ids + queue overflows
  uint64_t failed = 0, overflowed = 0, id_gaps = 0;
  double written_mib = 0;
};
BackendRun run_backend_recording(int lines) {
  BackendRun r;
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
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  uint64_t good = 0, gaps = 0, last_seq = 0;
  size_t bytes = 0;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(kSeconds)) {
    auto cap = (*cam)->next_capture(std::chrono::milliseconds(500));
    if (!cap || !cap->ok()) continue;
    if (good > 0 && cap->sequence > last_seq + 1) gaps += cap->sequence - last_seq - 1;
    last_seq = cap->sequence;
    const size_t n = cap->image.total() * cap->image.elemSize();
    if (::write(fd, cap->image.data, n) == static_cast<ssize_t>(n)) bytes += n;
    ++good;
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Counted over the measured interval only: buffers that pile up after it are not losses.
  const CaptureStats st = (*cam)->stats();
  ::fsync(fd);
  ::close(fd);
  std::filesystem::remove(path);
  (void)(*cam)->close();
  r.fps = static_cast<double>(good) / elapsed;
  r.failed = st.failed();
  r.overflowed = st.overflowed;
  r.id_gaps = gaps;
  r.lost = st.failed() + st.overflowed + gaps;
  r.written_mib = static_cast<double>(bytes) / (1024.0 * 1024.0);
  return r;
}

void BM_AravisRecordVsArvCameraTest(benchmark::State& state) {
  const int lines = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const ToolRun before = run_arv_camera_test(lines);
    const BackendRun ours = run_backend_recording(lines);
    const ToolRun after = run_arv_camera_test(lines);
    const double tool_fps = 0.5 * (before.fps + after.fps);
    state.counters["arv_camera_test_fps"] = tool_fps;
    state.counters["lscal_record_fps"] = ours.fps;
    state.counters["ratio"] = tool_fps > 0 ? ours.fps / tool_fps : 0.0;
    state.counters["lscal_lost"] = static_cast<double>(ours.lost);
    state.counters["lscal_failed"] = static_cast<double>(ours.failed);
    state.counters["lscal_overflowed"] = static_cast<double>(ours.overflowed);
    state.counters["lscal_id_gaps"] = static_cast<double>(ours.id_gaps);
    state.counters["tool_failures"] = static_cast<double>(std::max(before.failures, 0L) + std::max(after.failures, 0L));
    state.counters["written_MiB"] = ours.written_mib;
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
