// The control protocol (docs/control-protocol.md): newline-delimited JSON over a Unix stream socket.
//
//   request:  {"id": 7, "cmd": "new-session", "name": "bench-1"}
//   reply:    {"id": 7, "ok": true, "result": {...}}
//             {"id": 7, "ok": false, "error": {"code": "bad_request", "message": "..."}}
//   event:    {"event": "pose", "data": {...}}   (only to clients that sent "watch")
//
// Requests are validated here, before the daemon sees them: one JSON object per line, a known
// "cmd", exactly the arguments that command takes with the right types, session names without
// path separators. A line longer than the limit is refused and the connection closed.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/daemon/state_machine.h"

namespace lscal::daemon {

struct Request {
  nlohmann::json id;  // echoed; null when absent
  Operation operation = Operation::kStatus;
  std::string session;  // new-session: the name; replay/result: the session (optional for result)
  bool wait = false;    // capture/calibrate: reply only when the work is done
  bool resume = false;  // new-session: append to the existing session NAME (after a restart)
  bool verify = false;  // new-session: a verify session (each accepted pose is verified against the rig file)
  std::optional<int> lines;  // scan: lines to record (default: the config's scan.lines)
};

// Error codes of the protocol ("code" of an error reply).
inline constexpr const char* kCodeBadRequest = "bad_request";        // malformed JSON, wrong types, bad names
inline constexpr const char* kCodeUnknownCommand = "unknown_command";
inline constexpr const char* kCodeTooLong = "request_too_long";
inline constexpr const char* kCodeRateLimited = "rate_limited";      // too many requests on this connection
inline constexpr const char* kCodeRefused = "refused";               // not allowed in the current state
inline constexpr const char* kCodeFailed = "failed";                 // the operation ran and failed

struct ProtocolError {
  std::string code;
  std::string message;
  nlohmann::json id;
};

// Parses one line (without its '\n'). On failure, the error reply to send.
struct ParsedRequest {
  std::optional<Request> request;
  std::optional<ProtocolError> error;
};
ParsedRequest parse_request(const std::string& line);

// Session names: 1..64 characters of [A-Za-z0-9_.-], not starting with '.', no path separators.
Status check_session_name(const std::string& name);

// Command names as on the wire / lscalctl's command line, e.g. "discard-last".
std::optional<Operation> parse_command(const std::string& name);

// Who may send a command through the web console (web_api.h); the control socket's peers, already
// checked by their credentials, may send every command.
enum class Access {
  kQuery,    // reads the daemon's state: the read-only role (anyone who reaches the console)
  kOperate,  // changes it: the operator role (token, session cookie, CSRF token)
  kLocal,    // the control socket only (shutdown, web-token)
};
const char* to_string(Access access);
std::optional<Access> command_access(const std::string& name);
// The command table as JSON, for clients that build their requests from it (the web page):
// [{name, access, string_args, bool_args, required, allowed_in: the states whose transition()
// allows it}], in name order.
nlohmann::json describe_commands();

std::string reply_ok(const nlohmann::json& id, const nlohmann::json& result);
std::string reply_error(const nlohmann::json& id, const std::string& code, const std::string& message);
std::string event_line(const std::string& name, const nlohmann::json& data);

// The protocol code for an error the daemon's work returned.
const char* protocol_code(const Error& error);

}  // namespace lscal::daemon
