#include "lscal/acquire/replay.h"

#include <system_error>

namespace lscal::acquire {

Status ReplaySource::check() const {
  if (entries_.empty()) return Error(ErrorCode::kInvalidArgument, "replay: the session has no entries");
  for (size_t i = 0; i < entries_.size(); ++i) {
    for (const auto* p : {&entries_[i].frame_image, &entries_[i].line_image}) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(*p, ec))
        return Error(ErrorCode::kNotFound,
                     "replay: entry " + std::to_string(i + 1) + ": image '" + p->string() + "' does not exist");
    }
  }
  return Status::ok();
}

std::optional<ReplayEntry> ReplaySource::entry(uint64_t sequence) const {
  if (sequence == 0 || sequence > entries_.size()) return std::nullopt;
  return entries_[sequence - 1];
}

}  // namespace lscal::acquire
