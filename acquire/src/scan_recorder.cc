#include "lscal/acquire/scan_recorder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <pthread.h>
#include <thread>

#include "lscal/acquire/line_timeline.h"

namespace lscal::acquire {

namespace {

// What the stream thread hands the disk thread, in line order.
struct Event {
  enum Kind { kChunk, kLost, kFrame } kind = kChunk;
  int line = 0;        // first line (chunk, lost) or the trigger line (frame)
  int count = 0;       // lost lines
  std::string cause;   // lost
  cv::Mat image;       // chunk, frame
  int64_t first_ns = 0, last_ns = 0;
  ScanTrigger frame{};  // frame: its line, time and pairing
};

// The bounded ring between the threads: push refuses a chunk when ring_chunks are waiting.
class Ring {
 public:
  explicit Ring(size_t chunks) : capacity_(chunks) {}
  bool push(Event e) {
    std::lock_guard lock(mutex_);
    if (e.kind == Event::kChunk) {
      if (chunks_ >= capacity_) return false;
      ++chunks_;
      peak_ = std::max(peak_, chunks_);
    }
    queue_.push_back(std::move(e));
    wake_.notify_one();
    return true;
  }
  std::optional<Event> pop() {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [&] { return !queue_.empty() || closed_; });
    if (queue_.empty()) return std::nullopt;
    Event e = std::move(queue_.front());
    queue_.pop_front();
    if (e.kind == Event::kChunk) --chunks_;
    return e;
  }
  void close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    wake_.notify_all();
  }
  size_t peak() const {
    std::lock_guard lock(mutex_);
    return peak_;
  }

 private:
  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Event> queue_;
  size_t chunks_ = 0, peak_ = 0;
  bool closed_ = false;
};

}  // namespace

Status ScanRecordOptions::check() const {
  if (lines < 2) return Error(ErrorCode::kInvalidArgument, "scan: lines must be at least 2");
  if (trigger_every < 0) return Error(ErrorCode::kInvalidArgument, "scan: trigger_every must be >= 0 (0: no frames)");
  if (first_trigger < 0) return Error(ErrorCode::kInvalidArgument, "scan: first_trigger must be >= 0");
  if (chunk_lines < 1) return Error(ErrorCode::kInvalidArgument, "scan: chunk_lines must be at least 1");
  if (ring_chunks < 1) return Error(ErrorCode::kInvalidArgument, "scan: ring_chunks must be at least 1");
  if (line_latency.count() < 0) return Error(ErrorCode::kInvalidArgument, "scan: line_latency must be >= 0");
  if (chunk_compression < 0 || chunk_compression > 9)
    return Error(ErrorCode::kInvalidArgument, "scan: chunk_compression must be a zlib level in [0, 9] (0: stored, fastest)");
  return Status::ok();
}

int ScanRecordResult::lost_lines() const {
  int n = 0;
  for (const ScanLoss& l : losses) n += l.lines;
  return n;
}

Expected<ScanRecordResult> record_scan(LineScanCameraDevice& line_camera, FrameCameraDevice& frame_camera, TriggerOutput& trigger,
                                       ScanWriter& writer, const ScanRecordOptions& options) {
  if (Status s = options.check(); !s) return s.error();
  const auto& config = line_camera.config();
  if (!config) return Error(ErrorCode::kInvalidArgument, line_camera.name() + ": configure the line camera before a scan");
  if (config->trigger == TriggerSource::kSoftware)
    return Error(ErrorCode::kInvalidArgument, line_camera.name() + ": a scan streams: trigger must be free running or a line input (Line0..2)");
  const int per_buffer = config->lines_per_capture;
  if (Status s = writer.set_chunk_compression(options.chunk_compression); !s) return s.error();
  const LineClock& clock = writer.description().clock;
  if (config->encoder_triggered() && (clock.kind != LineClock::Kind::kEncoder || clock.encoder_divider != config->encoder_divider))
    return Error(ErrorCode::kInvalidArgument,
                 line_camera.name() + ": the camera takes a line every " + std::to_string(config->encoder_divider) +
                     " encoder pulses (trigger_selector LineStart) but the scan's line_clock is " +
                     (clock.kind == LineClock::Kind::kEncoder ? "an encoder with divider " + std::to_string(clock.encoder_divider)
                                                             : std::string("a time clock")) +
                     ": record it with the camera's clock (LineScanConfig::scan_line_clock)");
  if (!config->encoder_triggered() && config->trigger == TriggerSource::kFreeRunning && clock.kind != LineClock::Kind::kTime)
    return Error(ErrorCode::kInvalidArgument, line_camera.name() +
                                                  ": the camera runs free (a line rate) but the scan's line_clock is an encoder: "
                                                  "record it with a time clock (LineScanConfig::scan_line_clock)");
  // A frame camera without a trigger input streams: its frames are paired with the pulses by time.
  const bool by_time = frame_camera.negotiated() && !frame_camera.negotiated()->external_trigger;
  int64_t max_skew_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(options.max_frame_skew).count();
  if (by_time && max_skew_ns <= 0) max_skew_ns = static_cast<int64_t>(1e9 / frame_camera.negotiated()->frame_rate_hz);
  // The line stream's timeline gives a paired frame the scan line exposed at its own time; a frame
  // may come before the stream has passed that time, so it waits (in pulse order) until it has.
  // A free-running camera exposes a line every 1 / line rate; an encoder's lines come when they come.
  LineTimeline timeline(std::chrono::duration_cast<std::chrono::nanoseconds>(options.line_latency).count(),
                        clock.kind == LineClock::Kind::kTime ? 1e9 / clock.line_rate_hz : 0.0);

  ScanRecordResult result;
  Ring ring(options.ring_chunks);
  std::optional<Error> disk_error;  // set by the disk thread; the stream stops at it
  std::mutex disk_mutex;
  std::thread disk([&] {
    pthread_setname_np(pthread_self(), "lscal-scan-disk");
    while (auto e = ring.pop()) {
      {
        std::lock_guard lock(disk_mutex);
        if (disk_error) continue;  // drain: nothing more is written after a failure
      }
      Status s = e->kind == Event::kChunk ? writer.add_chunk(e->line, e->image, e->first_ns, e->last_ns)
                 : e->kind == Event::kLost ? writer.add_lost(e->line, e->count, e->cause)
                                           : writer.add_frame(e->frame, e->image);
      if (!s) {
        std::lock_guard lock(disk_mutex);
        disk_error = s.error();
      }
    }
  });

  if (Status s = frame_camera.start(); !s) {
    ring.close();
    disk.join();
    return s.error();
  }
  if (Status s = line_camera.start(); !s) {
    (void)frame_camera.stop();
    ring.close();
    disk.join();
    return s.error();
  }

  // The stream thread (this one): buffers -> chunks, gaps -> losses, trigger lines -> pulses.
  cv::Mat chunk;
  int chunk_first = 0, chunk_rows = 0;
  int64_t chunk_first_ns = 0, chunk_last_ns = 0;
  int next_line = 0;            // the next line expected from the stream
  int pending_lost_first = -1;  // a loss not yet in the ring (it would have gone in line order)
  int pending_lost = 0;
  std::string pending_cause;
  std::optional<uint64_t> first_sequence;
  int next_trigger = options.trigger_every > 0 ? options.first_trigger : -1;
  std::deque<int> triggered;  // lines whose frame is awaited, in pulse order
  std::optional<Error> stream_error;
  int64_t first_ns = 0, last_ns = 0;

  auto lose = [&](int first, int count, const std::string& cause) {
    if (count <= 0) return;
    // Consecutive losses of one cause merge into one range (in the result as in the journal).
    if (!result.losses.empty() && result.losses.back().first_line + result.losses.back().lines == first &&
        result.losses.back().cause == cause)
      result.losses.back().lines += count;
    else
      result.losses.push_back({first, count, cause});
    if (pending_lost > 0 && pending_lost_first + pending_lost == first && pending_cause == cause) {
      pending_lost += count;
      return;
    }
    if (pending_lost > 0) ring.push({Event::kLost, pending_lost_first, pending_lost, pending_cause, {}, 0, 0, {}});
    pending_lost_first = first, pending_lost = count, pending_cause = cause;
  };
  auto flush_chunk = [&] {
    if (chunk_rows == 0) return;
    if (pending_lost > 0) {
      ring.push({Event::kLost, pending_lost_first, pending_lost, pending_cause, {}, 0, 0, {}});
      pending_lost = 0;
    }
    // The chunk's rows go to the ring as they are (no copy); the next chunk gets a buffer of its own.
    Event e{Event::kChunk, chunk_first, 0, {}, chunk.rowRange(0, chunk_rows), chunk_first_ns, chunk_last_ns, {}};
    chunk.release();
    if (ring.push(std::move(e))) {
      result.recorded_lines += chunk_rows;
    } else {
      lose(chunk_first, chunk_rows, "ring full (the disk fell behind the stream)");
    }
    chunk_rows = 0;
  };
  // Streaming frame camera: pulses (line, rising edge) awaiting the first frame after them, and the
  // latest frame before (the only one held).
  struct Pulse {
    int line;
    int64_t ns;
  };
  std::deque<Pulse> pulses;
  std::optional<Capture> held;
  std::deque<Event> awaiting;  // paired frames waiting for the stream to pass their exposure
  auto pair_frame = [&](Capture f) {
    if (!f.ok()) return;  // counted by the camera's stats; a pulse pairs with the nearest good frame
    while (!pulses.empty() && f.host_timestamp_ns >= pulses.front().ns) {
      const Pulse p = pulses.front();
      pulses.pop_front();
      const bool take_held = held && p.ns - held->host_timestamp_ns < f.host_timestamp_ns - p.ns;
      const Capture& chosen = take_held ? *held : f;
      const int64_t skew = std::llabs(chosen.host_timestamp_ns - p.ns);
      if (skew > max_skew_ns) {
        ++result.frames_missing;
        result.notes.push_back("the frame nearest the pulse at line " + std::to_string(p.line) + " is " +
                               std::to_string(skew / 1000000.0) + " ms away (more than " + std::to_string(max_skew_ns / 1000000.0) +
                               " ms): left out");
        continue;
      }
      result.max_frame_skew_ms = std::max(result.max_frame_skew_ms, skew * 1e-6);
      Event e{Event::kFrame, p.line, 0, {}, chosen.image, chosen.host_timestamp_ns, 0, {}};
      e.frame.line = p.line;
      e.frame.timestamp_ns = chosen.host_timestamp_ns;
      e.frame.paired = ScanTrigger::Pairing::kTimestamp;
      e.frame.skew_ms = static_cast<double>(chosen.host_timestamp_ns - p.ns) * 1e-6;
      awaiting.push_back(std::move(e));
    }
    held = std::move(f);
  };
  // Frames whose exposure the stream has passed (all of them at the end) get their exposure line.
  auto place_frames = [&](bool end) {
    while (!awaiting.empty() && (end || timeline.covers(awaiting.front().frame.timestamp_ns))) {
      Event e = std::move(awaiting.front());
      awaiting.pop_front();
      const std::optional<double> at = timeline.line_at(e.frame.timestamp_ns, per_buffer);
      if (!at) {
        ++result.frames_missing;
        result.notes.push_back("the frame paired with the pulse at line " + std::to_string(e.line) +
                               " was exposed outside the line stream's time: left out (its line is unknown)");
        continue;
      }
      e.frame.exposure_line = *at;
      result.max_exposure_offset_lines = std::max(result.max_exposure_offset_lines, std::abs(*at - e.line));
      ring.push(std::move(e));
      ++result.frames;
    }
    if (!awaiting.empty()) timeline.forget_before(awaiting.front().frame.timestamp_ns);
    else if (!pulses.empty()) timeline.forget_before(pulses.front().ns - max_skew_ns);
    else timeline.forget_before(last_ns - max_skew_ns);  // a later pulse pairs no frame older than this
  };
  auto take_frames = [&](std::chrono::milliseconds wait) {
    if (by_time) {
      // Everything queued now, without waiting (a camera that runs behind — next_capture waits
      // for a frame it owes — must not hold the stream thread); at the end (wait > 0) until every
      // pulse has a frame after it.
      if (wait.count() == 0) {
        while (auto f = frame_camera.try_next_capture()) pair_frame(std::move(*f));
        return;
      }
      while (!pulses.empty()) {
        auto f = frame_camera.next_capture(wait);
        if (!f) return;
        pair_frame(std::move(*f));
      }
      return;
    }
    while (!triggered.empty()) {
      auto f = frame_camera.next_capture(wait);
      if (!f) return;
      const int line = triggered.front();
      triggered.pop_front();
      if (!f->ok()) {
        ++result.frames_missing;
        result.notes.push_back("the frame at line " + std::to_string(line) + " failed (" + to_string(f->status) + ")");
        continue;
      }
      Event e{Event::kFrame, line, 0, {}, f->image, f->host_timestamp_ns, 0, {}};
      e.frame.line = line;
      e.frame.timestamp_ns = f->host_timestamp_ns;
      e.frame.paired = ScanTrigger::Pairing::kTriggered;
      ring.push(std::move(e));
      ++result.frames;
    }
  };

  const int want_lines = (options.lines + per_buffer - 1) / per_buffer * per_buffer;
  while (next_line < want_lines) {
    {
      std::lock_guard lock(disk_mutex);
      if (disk_error) break;
    }
    auto c = line_camera.next_capture(options.buffer_timeout);
    if (!c) {
      stream_error = c.error();
      break;
    }
    if (!first_sequence) first_sequence = c->sequence;
    const int line = static_cast<int>((c->sequence - *first_sequence) * static_cast<uint64_t>(per_buffer));
    if (line < next_line) continue;  // a duplicate or reordered buffer: already counted
    if (line > next_line) {
      // The gap's last buffers are the ones the camera's queue dropped (this thread fell behind),
      // the rest never reached the host (the backend says why: an underrun, or nothing arrived).
      flush_chunk();
      const int gap = line - next_line;
      const int overflowed = static_cast<int>(std::min<uint64_t>(c->overflowed_before, static_cast<uint64_t>(gap / per_buffer))) * per_buffer;
      lose(next_line, gap - overflowed, c->gap_cause.empty() ? "frame-id gap" : c->gap_cause);
      lose(line - overflowed, overflowed, "queue full (the recorder fell behind the camera)");
      next_line = line;
      chunk_first = next_line;
    }
    if (!c->ok()) {
      flush_chunk();
      lose(line, per_buffer, c->status == CaptureStatus::kMissingPackets ? "missing packets" : to_string(c->status));
      next_line = line + per_buffer;
      chunk_first = next_line;
    } else {
      if (chunk_rows == 0) {
        if (chunk.empty()) chunk.create(options.chunk_lines + per_buffer, c->image.cols, c->image.type());
        chunk_first = line;
        chunk_first_ns = c->host_timestamp_ns;
      }
      c->image.copyTo(chunk.rowRange(chunk_rows, chunk_rows + c->image.rows));
      chunk_rows += c->image.rows;
      chunk_last_ns = c->host_timestamp_ns;
      next_line = line + c->image.rows;
      if (by_time) {
        const std::optional<int64_t> on_host = device_time_on_host_clock(*c);
        timeline.add(next_line - 1, c->host_timestamp_ns, on_host.value_or(c->device_timestamp_ns), on_host.has_value());
      }
      if (chunk_rows >= options.chunk_lines) flush_chunk();
    }
    if (!first_ns) first_ns = c->host_timestamp_ns;
    last_ns = c->host_timestamp_ns;
    // Frames: a pulse for every trigger line the stream has now passed.
    while (next_trigger >= 0 && next_trigger < next_line && next_trigger < want_lines) {
      if (auto p = trigger.pulse(); p) {
        if (by_time) pulses.push_back({next_trigger, p->rising_edge_ns});
        else triggered.push_back(next_trigger);
      } else {
        ++result.frames_missing;
        result.notes.push_back("trigger at line " + std::to_string(next_trigger) + ": " + p.error().message);
      }
      next_trigger += options.trigger_every;
    }
    take_frames(std::chrono::milliseconds(0));
    if (by_time) place_frames(false);
  }
  (void)line_camera.stop();
  result.transport = line_camera.transport_stats();
  flush_chunk();
  take_frames(std::chrono::milliseconds(1000));  // the last frames are still on their way
  place_frames(true);
  result.frames_missing += static_cast<int>(triggered.size() + pulses.size());
  for (int l : triggered) result.notes.push_back("the frame at line " + std::to_string(l) + " did not come");
  for (const Pulse& p : pulses) result.notes.push_back("no frame came after the pulse at line " + std::to_string(p.line));
  result.frames_by_timestamp = by_time;
  held.reset();
  (void)frame_camera.stop();
  if (pending_lost > 0) ring.push({Event::kLost, pending_lost_first, pending_lost, pending_cause, {}, 0, 0, {}});
  ring.close();
  disk.join();
  result.peak_ring = ring.peak();
  result.seconds = (last_ns - first_ns) * 1e-9;
  result.lines = writer.next_line();
  if (disk_error) {
    result.status = "failed: " + disk_error->message;
    result.notes.push_back("the scan ended at line " + std::to_string(writer.next_line()) + ": " + disk_error->message);
  } else if (stream_error) {
    result.status = "failed: " + stream_error->message;
  } else {
    result.status = "complete";
  }
  if (Status s = writer.finish(result.status); !s) result.notes.push_back("the end line was not written: " + s.error().message);
  if (stream_error && result.recorded_lines == 0) return *stream_error;
  return result;
}

}  // namespace lscal::acquire
