// libFuzzer target: the pose metadata reader (session.h, parse_journal; journal.jsonl).
// Any input gives the poses or an error naming the file; accepted poses have unique, valid ids and
// safe, unique image file names.
#include <cstdio>
#include <cstdlib>
#include <set>

#include "fuzz_support.h"
#include "lscal/calib/session.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string source = "fuzz-journal.jsonl";
  const auto journal = lscal::parse_journal(lscal::fuzz::as_string(data, size), source);
  lscal::fuzz::require_named_error(journal, source);
  if (!journal) return 0;
  if (journal->poses.size() != journal->line_numbers.size()) std::abort();
  std::set<std::string> ids;
  std::set<std::string> files;
  for (const lscal::PoseRecord& p : journal->poses) {
    const bool ok = lscal::check_pose_id(p.id, "id") && lscal::check_relative_file_name(p.frame_image, "frame") &&
                    lscal::check_relative_file_name(p.line_image, "line") && ids.insert(p.id).second &&
                    files.insert(p.frame_image).second && files.insert(p.line_image).second;
    if (!ok) {
      std::fprintf(stderr, "the journal accepted a bad pose '%s'\n", p.id.c_str());
      std::abort();
    }
  }
  return 0;
}
