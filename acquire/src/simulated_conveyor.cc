#include "lscal/acquire/simulated_conveyor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "lscal/acquire/capture.h"

namespace lscal::acquire {

Status BeltMotion::check() const {
  if (!(speed_m_per_s > 0) || !std::isfinite(speed_m_per_s))
    return Error(ErrorCode::kInvalidArgument, "belt: speed_m_per_s must be a positive speed");
  if (!(variation >= 0 && variation < 1))
    return Error(ErrorCode::kInvalidArgument, "belt: variation must be in [0, 1) (a relative amplitude; the belt never stops)");
  if (!(period_s > 0) || !std::isfinite(period_s)) return Error(ErrorCode::kInvalidArgument, "belt: period_s must be positive");
  return Status::ok();
}

double BeltMotion::speed_at(double tau) const {
  return tau < 0 ? 0 : speed_m_per_s * (1 - variation * std::sin(2 * std::numbers::pi * tau / period_s));
}

double BeltMotion::position_m(double tau) const {
  if (tau <= 0) return 0;
  const double w = 2 * std::numbers::pi / period_s;
  return speed_m_per_s * (tau + variation / w * (std::cos(w * tau) - 1));
}

double BeltMotion::time_at(double x) const {
  if (x <= 0) return 0;
  // v (1 - a) tau <= x(tau) <= v tau brackets the root; Newton inside the bracket, bisection when it leaves.
  double lo = x / speed_m_per_s, hi = x / (speed_m_per_s * (1 - variation));
  double tau = lo;
  for (int i = 0; i < 100 && hi - lo > 1e-13; ++i) {
    const double f = position_m(tau) - x;
    if (f < 0) lo = tau;
    else hi = tau;
    double next = tau - f / speed_at(tau);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - tau) < 1e-13) return next;
    tau = next;
  }
  return tau;
}

Expected<std::shared_ptr<SimulatedConveyor>> SimulatedConveyor::create(BeltMotion motion, std::shared_ptr<InMemoryGpioLine> encoder,
                                                                       double metres_per_tick) {
  if (Status s = motion.check(); !s) return s.error();
  if (encoder && !(metres_per_tick > 0))
    return Error(ErrorCode::kInvalidArgument, "belt: an encoder needs metres_per_tick > 0 (travel per pulse)");
  return std::shared_ptr<SimulatedConveyor>(new SimulatedConveyor(motion, std::move(encoder), metres_per_tick));
}

SimulatedConveyor::~SimulatedConveyor() { stop(); }

void SimulatedConveyor::start() {
  std::lock_guard lock(mutex_);
  if (start_ns_.load() != 0) return;
  start_ns_ = monotonic_now_ns();
  if (encoder_) thread_ = std::thread([this] { run_encoder(); });
}

void SimulatedConveyor::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

double SimulatedConveyor::position_m(int64_t t_ns) const {
  const int64_t t0 = start_ns_.load();
  if (t0 == 0) return 0;
  return motion_.position_m((t_ns - t0) * 1e-9);
}

void SimulatedConveyor::run_encoder() {
  const int64_t t0 = start_ns_.load();
  auto due_ns = [&](uint64_t m) { return t0 + static_cast<int64_t>(std::llround(motion_.time_at(m * metres_per_tick_) * 1e9)); };
  std::unique_lock lock(mutex_);
  int64_t due = due_ns(0);
  for (uint64_t m = 0;; ++m) {
    // steady_clock is the clock of monotonic_now_ns(); a tick already due is driven at once.
    if (wake_.wait_until(lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due)), [this] { return stop_; })) return;
    const int64_t next = due_ns(m + 1);
    lock.unlock();
    encoder_->set_level(true, due);
    encoder_->set_level(false, due + (next - due) / 2);
    ++ticks_;
    lock.lock();
    due = next;
  }
}

std::optional<Expected<cv::Mat>> BeltScanRenderer::lines_at(const std::vector<int64_t>& exposure_ns) {
  const cv::Mat& image = scan_->scan().image;
  cv::Mat out(static_cast<int>(exposure_ns.size()), image.cols, image.type());
  for (size_t i = 0; i < exposure_ns.size(); ++i) {
    const double row = std::clamp(std::round(row_at(exposure_ns[i])), 0.0, static_cast<double>(image.rows - 1));
    image.row(static_cast<int>(row)).copyTo(out.row(static_cast<int>(i)));
  }
  return Expected<cv::Mat>(std::move(out));
}

}  // namespace lscal::acquire
