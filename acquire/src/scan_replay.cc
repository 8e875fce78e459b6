#include "lscal/acquire/scan_replay.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

namespace lscal::acquire {

namespace {

constexpr CaptureStatus kFailedStatuses[] = {CaptureStatus::kMissingPackets, CaptureStatus::kTimeout, CaptureStatus::kSizeMismatch,
                                             CaptureStatus::kAborted, CaptureStatus::kFailed};

// The camera status a recorded loss came from (record_scan names a failed buffer's loss by its
// status), or kOk for a loss of buffers that never came (frame-id gap, ring full).
CaptureStatus status_of_loss(const std::string& cause) {
  for (CaptureStatus s : kFailedStatuses)
    if (cause == to_string(s)) return s;
  return CaptureStatus::kOk;
}

Expected<cv::Mat> read_unchanged(const std::string& path) {
  cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) return Error(ErrorCode::kIo, "scan replay: cannot read image '" + path + "'");
  return image;
}

// Each buffer's time after the first's: recorded where known, else interpolated by its first
// line between the nearest known ones (extrapolated at the mean recorded pace at the ends; a
// scan without two known times keeps 1 ms per buffer). Never decreasing.
std::vector<int64_t> offsets_of(const std::vector<int64_t>& times_ns, const std::vector<int>& lines) {
  std::vector<size_t> known;
  for (size_t i = 0; i < times_ns.size(); ++i)
    if (times_ns[i] != 0) known.push_back(i);
  double ns_per_line = 0;
  if (known.size() >= 2 && lines[known.back()] > lines[known.front()])
    ns_per_line = static_cast<double>(times_ns[known.back()] - times_ns[known.front()]) / (lines[known.back()] - lines[known.front()]);
  if (!(ns_per_line > 0)) ns_per_line = 1e6 / std::max(1, lines.size() > 1 ? lines[1] - lines[0] : 1);
  std::vector<double> t(times_ns.size());
  size_t next = 0;  // the first known buffer at or after i
  for (size_t i = 0; i < t.size(); ++i) {
    while (next < known.size() && known[next] < i) ++next;
    if (next < known.size() && known[next] == i) {
      t[i] = static_cast<double>(times_ns[i]);
    } else if (known.empty()) {
      t[i] = lines[i] * ns_per_line;
    } else if (next < known.size() && next > 0) {
      const size_t p = known[next - 1], n = known[next];
      t[i] = static_cast<double>(times_ns[p]) + static_cast<double>(times_ns[n] - times_ns[p]) * (lines[i] - lines[p]) / (lines[n] - lines[p]);
    } else {
      const size_t k = next < known.size() ? known[next] : known[next - 1];
      t[i] = static_cast<double>(times_ns[k]) + (lines[i] - lines[k]) * ns_per_line;
    }
  }
  std::vector<int64_t> out(t.size());
  for (size_t i = 0; i < t.size(); ++i) out[i] = std::max<int64_t>(i ? out[i - 1] : 0, std::llround(t[i] - t[0]));
  return out;
}

}  // namespace

Expected<std::shared_ptr<ScanReplaySource>> ScanReplaySource::from_scan(ScanDirectory scan, int lines_per_buffer, int first_trigger,
                                                                        int trigger_every) {
  const std::string name = scan.dir.empty() ? std::string("scan") : scan.dir;
  if (!scan.recorded() || scan.chunks.empty())
    return Error(ErrorCode::kInvalidArgument, name + ": only a recorded scan (chunks in a journal) replays through the cameras");
  std::shared_ptr<ScanReplaySource> s(new ScanReplaySource());
  // Buffers: whole buffers of the recording's size where every chunk and loss falls on them.
  int per = std::max(1, lines_per_buffer);
  for (const ScanChunk& c : scan.chunks) per = std::gcd(per, std::gcd(c.first_line, c.lines));
  for (const ScanLoss& l : scan.lost) per = std::gcd(per, std::gcd(l.first_line, l.lines));
  per = std::gcd(per, scan.lines);
  s->per_buffer_ = per;
  s->chunk_lines_ = scan.chunk_lines;
  if (s->chunk_lines_ <= 0)
    for (const ScanChunk& c : scan.chunks) s->chunk_lines_ = std::max(s->chunk_lines_, c.lines);

  size_t chunk = 0, loss = 0;
  for (int line = 0; line < scan.lines; line += per) {
    while (chunk < scan.chunks.size() && scan.chunks[chunk].end_line() <= line) ++chunk;
    while (loss < scan.lost.size() && scan.lost[loss].first_line + scan.lost[loss].lines <= line) ++loss;
    Buffer b;
    b.sequence = static_cast<uint64_t>(line / per) + 1;
    b.first_line = line;
    if (chunk < scan.chunks.size() && scan.chunks[chunk].first_line <= line) {
      const ScanChunk& c = scan.chunks[chunk];
      // Exact at the chunk's first and last buffer, whose times record_scan stored.
      const int64_t n = c.lines / per, i = (line - c.first_line) / per;
      b.chunk = static_cast<int>(chunk);
      b.timestamp_ns = n > 1 ? c.first_ns + (c.last_ns - c.first_ns) * i / (n - 1) : c.first_ns;
    } else if (loss < scan.lost.size() && scan.lost[loss].first_line <= line) {
      b.status = status_of_loss(scan.lost[loss].cause);
      if (b.status == CaptureStatus::kOk) continue;  // never received: a gap in the numbering
      b.cause = scan.lost[loss].cause;
    } else {
      return Error(ErrorCode::kInvalidArgument, name + ": line " + std::to_string(line) + " is in no chunk and no lost record");
    }
    s->buffers_.push_back(std::move(b));
  }
  {
    std::vector<int64_t> times;
    std::vector<int> lines;
    for (const Buffer& b : s->buffers_) times.push_back(b.chunk >= 0 ? b.timestamp_ns : 0), lines.push_back(b.first_line);
    s->offsets_ns_ = offsets_of(times, lines);
  }

  // Triggers: the recording's when the frames fit them.
  const std::vector<ScanTrigger>& t = scan.triggers;
  const bool fits = trigger_every > 0 && !t.empty() && std::all_of(t.begin(), t.end(), [&](const ScanTrigger& x) {
    return x.line >= first_trigger && (x.line - first_trigger) % trigger_every == 0;
  });
  if (fits) {
    s->first_trigger_ = first_trigger, s->trigger_every_ = trigger_every;
  } else if (!t.empty()) {
    s->first_trigger_ = t.front().line;
    int step = 0;
    for (size_t i = 1; i < t.size(); ++i) step = std::gcd(step, t[i].line - t[i - 1].line);
    s->trigger_every_ = step > 0 ? step : std::max(1, scan.lines);  // one frame: one pulse
  }
  if (!t.empty()) {
    auto first = read_unchanged(scan.path(t.front().frame));
    if (!first) return first.error();
    s->frame_size_ = first->size();
    s->frame_depth_ = first->depth();
  }
  s->scan_ = std::move(scan);
  return s;
}

LineScanConfig ScanReplaySource::line_config() const {
  LineScanConfig c;
  c.width = scan_.sensor_pixels;
  c.lines_per_capture = per_buffer_;
  c.pixel_format = scan_.significant_bits == 8 ? LinePixelFormat::kMono8 : LinePixelFormat::kMono16;
  if (scan_.clock.kind == LineClock::Kind::kEncoder) {
    c.trigger = TriggerSource::kLine0;
    c.trigger_selector = TriggerSelector::kLineStart;
    c.encoder_divider = scan_.clock.encoder_divider;
    c.encoder_um_per_tick = scan_.clock.metres_per_tick * 1e6;
  } else {
    c.trigger = TriggerSource::kFreeRunning;
    if (scan_.clock.line_rate_hz > 0) c.frame_rate_hz = scan_.clock.line_rate_hz / per_buffer_;
  }
  return c;
}

Status ScanReplaySource::check_line_config(const LineScanConfig& c) const {
  const std::string name = scan_.dir.empty() ? std::string("the scan") : scan_.dir;
  const LineClock& rec = scan_.clock;
  const auto setting = [&](const char* key, const std::string& what) {
    return Error(ErrorCode::kInvalidArgument, std::string("setting '") + key + "': replaying " + name + ": " + what);
  };
  if (c.lines_per_capture != per_buffer_)
    return setting("lines_per_capture", std::to_string(c.lines_per_capture) + " lines per buffer, but the replay streams the recording in buffers of " +
                                            std::to_string(per_buffer_) + ": set lines_per_capture " + std::to_string(per_buffer_));
  if (rec.kind == LineClock::Kind::kEncoder) {
    std::ostringstream um;
    um.precision(12);
    um << rec.metres_per_tick * 1e6;
    const std::string how = "trigger_selector LineStart, trigger Line0, encoder_divider " + std::to_string(rec.encoder_divider) +
                            " and encoder_um_per_tick " + um.str();
    if (!c.encoder_triggered())
      return setting("trigger_selector", std::string("it was recorded with an encoder clock (a line every ") + std::to_string(rec.encoder_divider) +
                                             " pulses of " + um.str() + " um), but the camera is configured " + to_string(c.trigger_selector) + " " +
                                             to_string(c.trigger) + ": replay it with " + how +
                                             " (the recorded line times stand in for the encoder's pulses)");
    if (c.encoder_divider != rec.encoder_divider)
      return setting("encoder_divider", "the camera takes a line every " + std::to_string(c.encoder_divider) + " encoder pulses, the recording every " +
                                            std::to_string(rec.encoder_divider) + ": set encoder_divider " + std::to_string(rec.encoder_divider));
    if (std::abs(c.encoder_um_per_tick * 1e-6 - rec.metres_per_tick) > 1e-9 * std::max(rec.metres_per_tick, 1e-12)) {
      std::ostringstream got;
      got.precision(12);
      got << c.encoder_um_per_tick;
      return setting("encoder_um_per_tick", got.str() + " um per encoder pulse, the recording's is " + um.str() + ": set encoder_um_per_tick " +
                                                um.str() + " (the scan's line clock must be the recorded one)");
    }
    return Status::ok();
  }
  if (c.encoder_triggered()) {
    std::ostringstream rate;
    rate << rec.line_rate_hz;
    return setting("trigger_selector", "it was recorded with a time clock (" + rate.str() +
                                           " lines/s), not an encoder: replay it with trigger_selector FrameStart (trigger FreeRunning)");
  }
  return Status::ok();
}

std::optional<int64_t> ScanReplaySource::buffer_offset_ns(uint64_t k) const {
  if (k < 1 || k > offsets_ns_.size()) return std::nullopt;
  return offsets_ns_[k - 1];
}

const ScanReplaySource::Buffer* ScanReplaySource::buffer(uint64_t k) const {
  return k >= 1 && k <= buffers_.size() ? &buffers_[k - 1] : nullptr;
}

Expected<cv::Mat> ScanReplaySource::buffer_lines(uint64_t k) const {
  const Buffer* b = buffer(k);
  if (!b) return Error(ErrorCode::kNotFound, "scan replay: the scan has " + std::to_string(buffers_.size()) + " buffers, not " + std::to_string(k));
  if (b->chunk < 0) return Error(ErrorCode::kNotFound, "scan replay: buffer " + std::to_string(k) + " was lost (" + b->cause + ")");
  std::lock_guard lock(mutex_);
  if (decoded_chunk_ != b->chunk) {
    auto image = read_unchanged(scan_.path(scan_.chunks[b->chunk].file));
    if (!image) return image.error();
    decoded_ = std::move(*image);
    decoded_chunk_ = b->chunk;
  }
  const int row = b->first_line - scan_.chunks[b->chunk].first_line;
  return decoded_.rowRange(row, row + per_buffer_).clone();
}

void ScanReplaySource::restamp_line(Capture& c) const {
  if (!c.trigger_sequence) return;
  const Buffer* b = buffer(*c.trigger_sequence);
  if (!b) {
    // Past the scan's end: numbered on after its last buffer (record_scan has stopped taking them).
    const uint64_t last = buffers_.empty() ? 0 : buffers_.back().sequence;
    c.sequence = last + (*c.trigger_sequence - buffers_.size());
    return;
  }
  c.sequence = b->sequence;
  c.host_timestamp_ns = c.device_timestamp_ns = b->timestamp_ns;  // 0: not recorded, as in the recording
  if (b->chunk < 0) {
    c.status = b->status;
    c.detail = "replayed loss (" + b->cause + ")";
    c.image.release();
  }
}

const ScanTrigger* ScanReplaySource::trigger_of(uint64_t pulse) const {
  if (pulse == 0 || trigger_every_ <= 0) return nullptr;
  const int64_t line = first_trigger_ + static_cast<int64_t>(pulse - 1) * trigger_every_;
  const auto& t = scan_.triggers;
  auto it = std::lower_bound(t.begin(), t.end(), line, [](const ScanTrigger& x, int64_t l) { return x.line < l; });
  return it != t.end() && it->line == line ? &*it : nullptr;
}

Expected<cv::Mat> ScanReplaySource::frame(uint64_t pulse) const {
  const ScanTrigger* t = trigger_of(pulse);
  if (!t)
    return Error(ErrorCode::kNotFound, "scan replay: no frame was recorded for trigger " + std::to_string(pulse) + " (line " +
                                           std::to_string(first_trigger_ + static_cast<int64_t>(std::max<uint64_t>(pulse, 1) - 1) * trigger_every_) + ")");
  return read_unchanged(scan_.path(t->frame));
}

void ScanReplaySource::restamp_frame(Capture& c) const {
  if (!c.trigger_sequence) return;
  if (const ScanTrigger* t = trigger_of(*c.trigger_sequence)) c.host_timestamp_ns = c.device_timestamp_ns = t->timestamp_ns;
}

}  // namespace lscal::acquire
