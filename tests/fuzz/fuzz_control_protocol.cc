// libFuzzer target: the control-protocol request parser (firmware_host/daemon protocol.h).
// Any line gives a request or an error reply; every reply the daemon would send for it is one line
// of valid JSON, and an accepted session name cannot leave the session root.
#include <cstdio>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "fuzz_support.h"
#include "lscal/daemon/protocol.h"

namespace {

void require_one_json_line(const std::string& reply) {
  const bool one_line = !reply.empty() && reply.back() == '\n' && reply.find('\n') == reply.size() - 1;
  if (!one_line || nlohmann::json::parse(reply, nullptr, false).is_discarded()) {
    std::fprintf(stderr, "reply is not one line of JSON: %s\n", reply.c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const lscal::daemon::ParsedRequest parsed = lscal::daemon::parse_request(lscal::fuzz::as_string(data, size));
  if (parsed.request.has_value() == parsed.error.has_value()) std::abort();  // exactly one of them
  if (parsed.error) {
    require_one_json_line(lscal::daemon::reply_error(parsed.error->id, parsed.error->code, parsed.error->message));
    return 0;
  }
  const lscal::daemon::Request& r = *parsed.request;
  if (!r.session.empty() && !lscal::daemon::check_session_name(r.session)) {
    std::fprintf(stderr, "accepted a bad session name '%s'\n", r.session.c_str());
    std::abort();
  }
  require_one_json_line(lscal::daemon::reply_ok(r.id, {{"session", r.session}}));
  return 0;
}
