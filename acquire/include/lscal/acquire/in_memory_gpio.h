// In-memory GPIO: lines that remember their level and edges and notify listeners, so that the
// in-memory trigger/button/LED backends and the simulated cameras' trigger inputs can be wired
// together like a real harness, and a test can press the button.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace lscal::acquire {

struct GpioEdge {
  bool level = false;
  int64_t timestamp_ns = 0;
};

class InMemoryGpioLine {
 public:
  using Listener = std::function<void(const GpioEdge&)>;

  bool level() const;
  // Sets the level; on a change records the edge and calls every listener (on this thread).
  void set_level(bool level);
  // The same with the edge's time given (a simulated source that stamps its edges with the
  // instant they were due, like the PeriodicTimer's ticks, so a late thread does not move them).
  void set_level(bool level, int64_t timestamp_ns);
  std::vector<GpioEdge> edges() const;
  uint64_t rising_edges() const;
  // Returns an id for remove_listener(). Listeners must not call add/remove_listener.
  int add_listener(Listener listener);
  void remove_listener(int id);

 private:
  mutable std::mutex mutex_;
  std::mutex notify_mutex_;  // keeps listener calls ordered
  bool level_ = false;
  std::vector<GpioEdge> edges_;
  std::map<int, Listener> listeners_;
  int next_id_ = 1;
};

// A named set of lines, created on first use; shared by every in-memory device of a rig.
class InMemoryGpioChip {
 public:
  std::shared_ptr<InMemoryGpioLine> line(const std::string& name);

 private:
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<InMemoryGpioLine>> lines_;
};

}  // namespace lscal::acquire
