// Acquisition throughput and latency against Aravis's fake GigE camera (one
// arv-fake-gv-camera-0.8 process for the whole run), inside a private network namespace: run it
// through bench/run_acquire_bench.sh, which does the `unshare -n`.
//
//  BM_AravisRecordVsArvCameraTest/<lines>: arv-camera-test-0.8 alone, then the lscal Aravis
//    backend free running with every capture recorded to a file by CaptureRecorder (its own
//    thread; fsync + rename at the end), then arv-camera-test-0.8 again, three times over;
//    counters: both rates, their ratio (target >= 0.95; also min and median of the rounds), lost buffers.
//  BM_AravisScanVsArvCameraTest/<lines_per_capture>/<stream_thread_priority>/<socket_buffer_KiB>/<packet_resend>/<chunk zlib level>/<chunk lines>/<ring chunks>/<Aravis buffers>/<packet socket>:
//    issue 14's throughput: a kScanLines-line scan recorded to disk by record_scan (acquire/scan_recorder.h)
//    from the fake camera free running at its highest frame rate through the lscal Aravis backend,
//    a frame (simulated camera on the in-memory trigger) every kTriggerEvery lines, alternating
//    with arv-camera-test-0.8 on the same geometry as above; counters: both line rates, their
//    ratio, CPU per line of each, lines lost by cause, RSS before / after / peak, the transport's
//    counters and how the receive threads were scheduled; per-thread CPU printed per round.
//  BM_TriggerToPair: software trigger -> stereo pair (Aravis line capture + simulated free-running
//    frame camera): median and p99 of the latency.
#include <fcntl.h>
#include <sys/resource.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <dirent.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <fstream>
#include <map>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "lscal/acquire/capture_recorder.h"
#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scan_recorder.h"
#include "lscal/acquire/scene_renderer.h"
#include "lscal/acquire/stereo_capture.h"
#include "lscal/calib/session/scan_writer.h"

namespace lscal::acquire {
namespace {

constexpr double kSeconds = 4.0;
}  // namespace
pid_t g_fake_camera = 0;  // the arv-fake-gv-camera-0.8 process (set by main)
namespace {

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
// Reads utime + stime (ms) from a /proc/.../stat line (fields 14 and 15, after the "(comm)").
double stat_cpu_ms(const std::string& path, std::string* comm = nullptr) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return 0;
  const size_t open = line.find('('), close = line.rfind(')');
  if (open == std::string::npos || close == std::string::npos) return 0;
  if (comm != nullptr) *comm = line.substr(open + 1, close - open - 1);
  std::istringstream rest(line.substr(close + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return 1e3 * static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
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


// ---- issue 14: a scan recorded to disk from the fake camera, against arv-camera-test ----

constexpr int kScanLines = 100000;
constexpr int kTriggerEvery = 1000;

long status_kb(const std::string& key) {  // a "Vm...:" line of /proc/self/status
  std::ifstream in("/proc/self/status");
  std::string k;
  long value = -1;
  while (in >> k) {
    if (k == key + ":") {
      in >> value;
      return value;
    }
    in.ignore(1 << 20, '\n');
  }
  return value;
}

// The CPU time of every thread of this process while a scan runs, by thread name, from
// /proc/self/task every 100 ms. A thread that ends keeps its last sample (up to 100 ms of it missed).
class ThreadCpuSampler {
 public:
  ThreadCpuSampler() {
    sample(baseline_);
    thread_ = std::thread([this] {
      pthread_setname_np(pthread_self(), "bench-sampler");
      while (!stop_) {
        {
          std::lock_guard lock(mutex_);
          sample(last_);
          rss_kb_.push_back(status_kb("VmRSS"));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
  }
  std::map<std::string, double> finish() {
    stop_ = true;
    thread_.join();
    sample(last_);
    std::map<std::string, double> ms;
    for (const auto& [tid, v] : last_) {
      const auto b = baseline_.find(tid);
      ms[v.first] += v.second - (b != baseline_.end() ? b->second.second : 0.0);
    }
    return ms;
  }
  // Resident memory at 25, 50, 75 and 100 % of the sampled time (after finish()).
  std::vector<long> rss_quarters_kb() const {
    std::vector<long> q;
    for (int k = 1; k <= 4 && !rss_kb_.empty(); ++k) q.push_back(rss_kb_[(rss_kb_.size() - 1) * static_cast<size_t>(k) / 4]);
    return q;
  }

 private:
  using Samples = std::map<std::string, std::pair<std::string, double>>;  // tid -> (name, ms)
  static void sample(Samples& into) {
    DIR* d = opendir("/proc/self/task");
    if (d == nullptr) return;
    while (dirent* e = readdir(d)) {
      if (e->d_name[0] == '.') continue;
      std::string comm;
      const double ms = stat_cpu_ms(std::string("/proc/self/task/") + e->d_name + "/stat", &comm);
      if (!comm.empty()) into[e->d_name] = {comm, ms};
    }
    closedir(d);
  }
  Samples baseline_, last_;
  std::vector<long> rss_kb_;
  std::mutex mutex_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct ScanSetup {
  int lines_per_capture = 64;
  int priority = 0;           // LineScanConfig::stream_thread_priority
  int socket_buffer_kib = 0;  // LineScanConfig::socket_buffer_bytes / 1024
  bool packet_resend = true;
  int chunk_compression = 1;  // ScanRecordOptions::chunk_compression
  int chunk_lines = 1024;     // ScanRecordOptions::chunk_lines (at least one buffer)
  int ring_chunks = 8;        // ScanRecordOptions::ring_chunks
  int buffer_count = 32;      // LineScanConfig::buffer_count (Aravis buffers)
  bool packet_socket = true;  // LineScanConfig::packet_socket
};

struct ScanRun {
  bool ok = false;
  std::string error, status;
  int lines = 0, recorded = 0, frames = 0, frames_missing = 0;
  size_t peak_ring = 0;
  std::vector<ScanLoss> losses;
  double seconds = 0, lines_per_s = 0, cpu_us_per_line = 0, fake_cpu_us_per_line = 0;
  long rss_before_kb = 0, rss_after_kb = 0, rss_peak_kb = 0;
  std::vector<long> rss_quarters_kb;  // during the scan, at 25/50/75/100 % of its time
  TransportStats transport;
  CaptureStats stats;
  std::map<std::string, double> thread_ms;
};

ScanRun run_backend_scan(const ScanSetup& setup) {
  ScanRun r;
  BackendContext ctx;
  ctx.renderer = std::make_shared<FlatRenderer>();
  ctx.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
  ctx.gpio = std::make_shared<InMemoryGpioChip>();
  auto line = make_line_scan_camera(spec("line_camera", "aravis", {{"address", "127.0.0.1"}}));
  auto frame = make_frame_camera(spec("frame_camera", "simulated", {}), ctx);
  auto trigger = make_trigger_output(spec("trigger", "in_memory", {{"pulse_width_us", "20"}}), ctx);
  if (!line || !frame || !trigger) return r.error = "cannot make the devices", r;
  LineScanConfig lc;
  lc.width = 2048;
  lc.lines_per_capture = setup.lines_per_capture;
  lc.trigger = TriggerSource::kFreeRunning;
  lc.frame_rate_hz = 1000;  // the fake's maximum: it then sends as fast as it can
  lc.buffer_count = setup.buffer_count;
  lc.stream_thread_priority = setup.priority;
  lc.socket_buffer_bytes = setup.socket_buffer_kib * 1024;
  lc.packet_resend = setup.packet_resend;
  lc.packet_socket = setup.packet_socket;
  FrameCameraConfig fc;
  fc.width = 640;
  fc.height = 480;
  fc.external_trigger = true;
  Status opened = (*line)->open();
  if (opened) opened = (*line)->configure(lc);
  if (opened) opened = (*frame)->open();
  if (opened) opened = (*frame)->configure(fc);
  if (opened) opened = (*trigger)->open();
  if (!opened) return r.error = opened.error().message, r;
  const char* where = std::getenv("LSCAL_BENCH_DIR");
  const std::filesystem::path out = std::filesystem::path(where ? where : std::filesystem::temp_directory_path().string()) /
                                    ("lscal_scan_bench_" + std::to_string(getpid()));
  std::filesystem::remove_all(out);
  ScanDirectory d;
  d.sensor_pixels = lc.width;
  d.clock.line_rate_hz = lc.frame_rate_hz * lc.lines_per_capture;  // nominal
  d.chunk_lines = std::max(setup.chunk_lines, lc.lines_per_capture);
  auto writer = ScanWriter::create(out, d);
  if (!writer) return r.error = writer.error().message, r;
  ScanRecordOptions o;
  o.lines = kScanLines;
  o.trigger_every = kTriggerEvery;
  o.first_trigger = kTriggerEvery / 2;
  o.chunk_lines = d.chunk_lines;
  o.ring_chunks = static_cast<size_t>(setup.ring_chunks);
  o.chunk_compression = setup.chunk_compression;
  { std::ofstream("/proc/self/clear_refs") << "5"; }  // resets VmHWM: the peak is this scan's
  r.rss_before_kb = status_kb("VmRSS");
  const double cpu0 = cpu_ms(RUSAGE_SELF);
  const std::string fake_stat = "/proc/" + std::to_string(g_fake_camera) + "/stat";
  const double fake0 = stat_cpu_ms(fake_stat);
  ThreadCpuSampler threads;
  auto result = record_scan(**line, **frame, **trigger, *writer, o);
  r.thread_ms = threads.finish();
  r.rss_quarters_kb = threads.rss_quarters_kb();
  const double cpu = cpu_ms(RUSAGE_SELF) - cpu0;
  const double fake = stat_cpu_ms(fake_stat) - fake0;
  r.rss_after_kb = status_kb("VmRSS");
  r.rss_peak_kb = status_kb("VmHWM");
  r.transport = (*line)->transport_stats();
  r.stats = (*line)->stats();
  (void)(*line)->close();
  (void)(*frame)->close();
  std::filesystem::remove_all(out);
  if (!result) return r.error = result.error().message, r;
  r.ok = true;
  r.status = result->status;
  r.lines = result->lines;
  r.recorded = result->recorded_lines;
  r.losses = result->losses;
  r.frames = result->frames;
  r.frames_missing = result->frames_missing;
  r.peak_ring = result->peak_ring;
  r.seconds = result->seconds;
  r.lines_per_s = result->seconds > 0 ? result->lines / result->seconds : 0;
  r.cpu_us_per_line = result->lines > 0 ? 1e3 * cpu / result->lines : 0;
  r.fake_cpu_us_per_line = result->lines > 0 ? 1e3 * fake / result->lines : 0;
  for (auto& [name, ms] : r.thread_ms) ms = result->lines > 0 ? 1e3 * ms / result->lines : 0;  // now us per line
  return r;
}

void BM_AravisScanVsArvCameraTest(benchmark::State& state) {
  ScanSetup setup;
  setup.lines_per_capture = static_cast<int>(state.range(0));
  setup.priority = static_cast<int>(state.range(1));
  setup.socket_buffer_kib = static_cast<int>(state.range(2));
  setup.packet_resend = state.range(3) != 0;
  setup.chunk_compression = static_cast<int>(state.range(4));
  setup.chunk_lines = static_cast<int>(state.range(5));
  setup.ring_chunks = static_cast<int>(state.range(6));
  setup.buffer_count = static_cast<int>(state.range(7));
  setup.packet_socket = state.range(8) != 0;
  const double per = setup.lines_per_capture;
  for (auto _ : state) {
    std::vector<double> ratios;
    double tool_sum = 0, ours_sum = 0, tool_cpu = 0, ours_cpu = 0;
    long rss_growth_max = 0, rss_peak_max = 0, rss_drift_max = 0;  // drift: RSS at the scan's end - at its first quarter
    std::map<std::string, int> lost_by_cause;
    int lost = 0, frames = 0, frames_missing = 0, failed_rounds = 0;
    uint64_t underruns = 0, missing_frames = 0, missing_packets = 0, resent = 0, overflowed = 0, socket_drops = 0;
    std::string stream_thread, receive_thread, receive_path;
    ToolRun before = run_arv_camera_test(setup.lines_per_capture);
    for (int round = 0; round < kRounds; ++round) {
      const ScanRun ours = run_backend_scan(setup);
      const ToolRun after = run_arv_camera_test(setup.lines_per_capture);
      const double tool_lps = 0.5 * (before.fps + after.fps) * per;
      const double tool_cpu_us = 1e3 * 0.5 * (before.cpu_ms_per_frame + after.cpu_ms_per_frame) / per;
      before = after;
      if (!ours.ok) {
        ++failed_rounds;
        std::printf("  round %d: scan failed: %s\n", round + 1, ours.error.c_str());
        continue;
      }
      ratios.push_back(tool_lps > 0 ? ours.lines_per_s / tool_lps : 0.0);
      std::printf("  round %d: arv-camera-test %.0f lines/s (%.3f us CPU/line); lscal scan %d lines in %.2f s = %.0f lines/s "
                  "(%.3f us CPU/line), ratio %.3f; %s; recorded %d, lost %d; frames %d/%d; ring peak %zu; "
                  "RSS %ld -> %ld kB (peak %ld); fake camera %.3f us CPU/line\n",
                  round + 1, tool_lps, tool_cpu_us, ours.lines, ours.seconds, ours.lines_per_s, ours.cpu_us_per_line,
                  ratios.back(), ours.status.c_str(), ours.recorded, ours.lines - ours.recorded, ours.frames,
                  ours.frames + ours.frames_missing, ours.peak_ring, ours.rss_before_kb, ours.rss_after_kb, ours.rss_peak_kb,
                  ours.fake_cpu_us_per_line);
      std::printf("    RSS during the scan at 25/50/75/100 %% of its time:");
      for (long kb : ours.rss_quarters_kb) std::printf(" %ld", kb);
      std::printf(" kB\n");
      for (const ScanLoss& l : ours.losses)
        std::printf("    lost lines %d..%d (%d): %s\n", l.first_line, l.first_line + l.lines - 1, l.lines, l.cause.c_str());
      std::printf("    CPU per line by thread (us):");
      for (const auto& [name, us] : ours.thread_ms)
        if (us >= 0.0005) std::printf(" %s %.3f;", name.c_str(), us);
      const TransportStats& t = ours.transport;
      std::printf("\n    Aravis: %llu buffers completed, %llu failed, %llu underruns, %llu missing frames, %llu missing "
                  "packets, %llu resend requests, %llu resent; %llu socket drops; device queue overflowed %llu; %s; stream thread %s, receive thread %s; "
                  "socket buffer %lld (rmem_max %lld)\n",
                  static_cast<unsigned long long>(t.completed_buffers), static_cast<unsigned long long>(t.failures),
                  static_cast<unsigned long long>(t.underruns), static_cast<unsigned long long>(t.missing_frames),
                  static_cast<unsigned long long>(t.missing_packets), static_cast<unsigned long long>(t.resend_requests),
                  static_cast<unsigned long long>(t.resent_packets), static_cast<unsigned long long>(t.socket_drops),
                  static_cast<unsigned long long>(ours.stats.overflowed), t.receive_path.c_str(),
                  t.stream_thread.c_str(), t.receive_thread.c_str(), static_cast<long long>(t.socket_buffer_requested),
                  static_cast<long long>(t.socket_buffer_limit));
      std::fflush(stdout);
      tool_sum += tool_lps;
      ours_sum += ours.lines_per_s;
      tool_cpu += tool_cpu_us;
      ours_cpu += ours.cpu_us_per_line;
      rss_growth_max = std::max(rss_growth_max, ours.rss_after_kb - ours.rss_before_kb);
      if (ours.rss_quarters_kb.size() == 4)
        rss_drift_max = std::max(rss_drift_max, ours.rss_quarters_kb[3] - ours.rss_quarters_kb[0]);
      rss_peak_max = std::max(rss_peak_max, ours.rss_peak_kb);
      for (const ScanLoss& l : ours.losses) lost_by_cause[l.cause] += l.lines;
      lost += ours.lines - ours.recorded;
      frames += ours.frames;
      frames_missing += ours.frames_missing;
      underruns += t.underruns;
      missing_frames += t.missing_frames;
      missing_packets += t.missing_packets;
      resent += t.resent_packets;
      socket_drops += t.socket_drops;
      overflowed += ours.stats.overflowed;
      stream_thread = t.stream_thread;
      receive_path = t.receive_path;
      receive_thread = t.receive_thread;
    }
    const double n = static_cast<double>(std::max<size_t>(ratios.size(), 1));
    std::sort(ratios.begin(), ratios.end());
    state.counters["arv_camera_test_lines_per_s"] = tool_sum / n;
    state.counters["lscal_scan_lines_per_s"] = ours_sum / n;
    state.counters["ratio"] = tool_sum > 0 ? ours_sum / tool_sum : 0.0;
    state.counters["ratio_min"] = ratios.empty() ? 0.0 : ratios.front();
    state.counters["ratio_median"] = ratios.empty() ? 0.0 : ratios[ratios.size() / 2];
    state.counters["tool_cpu_us_per_line"] = tool_cpu / n;
    state.counters["lscal_cpu_us_per_line"] = ours_cpu / n;
    state.counters["lines_lost"] = lost;
    state.counters["frames"] = frames;
    state.counters["frames_missing"] = frames_missing;
    state.counters["rss_growth_max_kB"] = static_cast<double>(rss_growth_max);
    state.counters["rss_peak_max_kB"] = static_cast<double>(rss_peak_max);
    state.counters["rss_drift_max_kB"] = static_cast<double>(rss_drift_max);
    state.counters["aravis_underruns"] = static_cast<double>(underruns);
    state.counters["aravis_missing_frames"] = static_cast<double>(missing_frames);
    state.counters["aravis_missing_packets"] = static_cast<double>(missing_packets);
    state.counters["aravis_resent_packets"] = static_cast<double>(resent);
    state.counters["queue_overflowed"] = static_cast<double>(overflowed);
    state.counters["socket_drops"] = static_cast<double>(socket_drops);
    state.counters["failed_rounds"] = failed_rounds;
    std::string causes;
    for (const auto& [cause, lines] : lost_by_cause) causes += (causes.empty() ? "" : "; ") + cause + ": " + std::to_string(lines);
    state.SetLabel("lost by cause: " + (causes.empty() ? std::string("none") : causes) + "; " + receive_path + "; stream thread " + stream_thread +
                   ", receive thread " + receive_thread);
  }
}
// lines per buffer / stream thread priority / socket buffer KiB / packet resend / chunk PNG zlib level / chunk lines /
// ring chunks / Aravis buffers / packet socket
BENCHMARK(BM_AravisScanVsArvCameraTest)
    ->Args({64, 0, 0, 1, 1, 1024, 8, 32, 1})  // the chunks deflated at level 1 (libpng)
    ->Args({64, 0, 0, 1, 0, 1024, 8, 32, 1})  // stored from here on
    ->Args({256, 0, 0, 1, 0, 1024, 8, 32, 1})
    ->Args({1024, 0, 0, 1, 0, 1024, 8, 32, 1})
    ->Args({256, 0, 0, 1, 0, 1024, 32, 32, 1})
    ->Args({256, 0, 0, 1, 0, 4096, 8, 32, 1})
    ->Args({256, 20, 0, 1, 0, 4096, 8, 32, 1})
    ->Args({256, 0, 0, 1, 0, 4096, 8, 32, 0})     // the UDP socket, the system's default buffer
    ->Args({256, 0, 4096, 1, 0, 4096, 8, 32, 0})  // the UDP socket, 4 MiB
    ->Args({256, 0, 0, 0, 0, 4096, 8, 32, 1})
    // two Aravis buffers: the receive thread must pop each within a buffer's time (losses by cause)
    ->Args({64, 0, 0, 1, 0, 1024, 8, 2, 1})
    ->Args({64, 20, 0, 1, 0, 1024, 8, 2, 1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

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
  lscal::acquire::g_fake_camera = fake;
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
