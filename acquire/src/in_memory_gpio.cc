#include "lscal/acquire/in_memory_gpio.h"

#include "lscal/acquire/capture.h"

namespace lscal::acquire {

bool InMemoryGpioLine::level() const {
  std::lock_guard lock(mutex_);
  return level_;
}

void InMemoryGpioLine::set_level(bool level) { set_level(level, monotonic_now_ns()); }

void InMemoryGpioLine::set_level(bool level, int64_t timestamp_ns) {
  std::lock_guard notify(notify_mutex_);
  GpioEdge edge;
  std::vector<Listener> listeners;
  {
    std::lock_guard lock(mutex_);
    if (level == level_) return;
    level_ = level;
    edge = {level, timestamp_ns};
    edges_.push_back(edge);
    for (const auto& [id, l] : listeners_) listeners.push_back(l);
  }
  for (const auto& l : listeners) l(edge);
}

std::vector<GpioEdge> InMemoryGpioLine::edges() const {
  std::lock_guard lock(mutex_);
  return edges_;
}

uint64_t InMemoryGpioLine::rising_edges() const {
  std::lock_guard lock(mutex_);
  uint64_t n = 0;
  for (const auto& e : edges_) n += e.level ? 1 : 0;
  return n;
}

int InMemoryGpioLine::add_listener(Listener listener) {
  std::lock_guard lock(mutex_);
  listeners_[next_id_] = std::move(listener);
  return next_id_++;
}

void InMemoryGpioLine::remove_listener(int id) {
  // Taking notify_mutex_ too: after this returns the listener is not running and will not run.
  std::lock_guard notify(notify_mutex_);
  std::lock_guard lock(mutex_);
  listeners_.erase(id);
}

std::shared_ptr<InMemoryGpioLine> InMemoryGpioChip::line(const std::string& name) {
  std::lock_guard lock(mutex_);
  auto& l = lines_[name];
  if (!l) l = std::make_shared<InMemoryGpioLine>();
  return l;
}

}  // namespace lscal::acquire
