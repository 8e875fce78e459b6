#include "lscal/daemon/protocol.h"

#include <map>
#include <set>

namespace lscal::daemon {
namespace {

struct CommandSpec {
  Operation operation;
  Access access;
  std::set<std::string> string_args;  // allowed string arguments
  std::set<std::string> required;
  std::set<std::string> bool_args;  // "wait", "resume", "verify"
  std::set<std::string> int_args = {};  // "lines" (positive)
};

const std::map<std::string, CommandSpec>& commands() {
  static const std::map<std::string, CommandSpec> table = {
      {"status", {Operation::kStatus, Access::kQuery, {}, {}, {}}},
      {"new-session", {Operation::kNewSession, Access::kOperate, {"name"}, {"name"}, {"resume", "verify"}}},
      {"capture", {Operation::kCapture, Access::kOperate, {}, {}, {"wait"}}},
      {"discard-last", {Operation::kDiscardLast, Access::kOperate, {}, {}, {}}},
      {"calibrate", {Operation::kCalibrate, Access::kOperate, {}, {}, {"wait"}}},
      {"result", {Operation::kResult, Access::kQuery, {"session"}, {}, {}}},
      {"replay", {Operation::kReplay, Access::kOperate, {"session"}, {"session"}, {"wait"}}},
      {"watch", {Operation::kWatch, Access::kQuery, {}, {}, {}}},
      {"shutdown", {Operation::kShutdown, Access::kLocal, {}, {}, {}}},
      {"view", {Operation::kView, Access::kQuery, {}, {}, {}}},
      {"web-token", {Operation::kWebToken, Access::kLocal, {}, {}, {}}},
      {"verify", {Operation::kVerify, Access::kOperate, {}, {}, {"wait"}}},
      {"scan", {Operation::kScan, Access::kOperate, {}, {}, {"wait"}, {"lines"}}},
  };
  return table;
}

ParsedRequest fail(const char* code, std::string message, nlohmann::json id = nullptr) {
  ParsedRequest p;
  p.error = ProtocolError{code, std::move(message), std::move(id)};
  return p;
}

}  // namespace

std::optional<Operation> parse_command(const std::string& name) {
  auto it = commands().find(name);
  if (it == commands().end()) return std::nullopt;
  return it->second.operation;
}

const char* to_string(Access access) {
  switch (access) {
    case Access::kQuery: return "query";
    case Access::kOperate: return "operate";
    case Access::kLocal: return "local";
  }
  return "?";
}

std::optional<Access> command_access(const std::string& name) {
  auto it = commands().find(name);
  if (it == commands().end()) return std::nullopt;
  return it->second.access;
}

nlohmann::json describe_commands() {
  nlohmann::json list = nlohmann::json::array();
  constexpr DaemonState kStates[] = {DaemonState::kIdle,        DaemonState::kArmed, DaemonState::kCapturing, DaemonState::kMeasuring,
                                     DaemonState::kCalibrating, DaemonState::kFault, DaemonState::kScanning};
  for (const auto& [name, spec] : commands()) {
    nlohmann::json allowed_in = nlohmann::json::array();  // from the state table, so a client never guesses it
    for (DaemonState s : kStates)
      if (transition(s, spec.operation).allowed) allowed_in.push_back(to_string(s));
    list.push_back({{"name", name}, {"access", to_string(spec.access)}, {"string_args", spec.string_args},
                    {"bool_args", spec.bool_args}, {"int_args", spec.int_args}, {"required", spec.required}, {"allowed_in", allowed_in}});
  }
  return list;
}

Status check_session_name(const std::string& name) {
  if (name.empty() || name.size() > 64)
    return Error(ErrorCode::kInvalidArgument, "session name must have 1..64 characters");
  if (name.find('/') != std::string::npos || name.find('\\') != std::string::npos)
    return Error(ErrorCode::kInvalidArgument, "session name '" + name + "' must not contain path separators");
  if (name[0] == '.') return Error(ErrorCode::kInvalidArgument, "session name '" + name + "' must not start with '.'");
  for (char c : name) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.';
    if (!ok) return Error(ErrorCode::kInvalidArgument, "session name '" + name + "': only [A-Za-z0-9_.-] are allowed");
  }
  return Status::ok();
}

ParsedRequest parse_request(const std::string& line) {
  nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return fail(kCodeBadRequest, "not valid JSON: send one JSON object per line");
  if (!j.is_object()) return fail(kCodeBadRequest, "a request must be a JSON object with a \"cmd\" string");
  nlohmann::json id = j.contains("id") ? j["id"] : nlohmann::json(nullptr);
  if (!id.is_null() && !id.is_number_integer() && !id.is_string())
    return fail(kCodeBadRequest, "\"id\" must be an integer or a string");
  if (!j.contains("cmd")) return fail(kCodeBadRequest, "missing \"cmd\"", id);
  if (!j["cmd"].is_string()) return fail(kCodeBadRequest, "\"cmd\" must be a string", id);
  const std::string cmd = j["cmd"].get<std::string>();
  auto it = commands().find(cmd);
  if (it == commands().end()) {
    std::string list;
    for (const auto& kv : commands()) list += (list.empty() ? "" : ", ") + kv.first;
    return fail(kCodeUnknownCommand, "unknown command '" + cmd + "' (commands: " + list + ")", id);
  }
  const CommandSpec& spec = it->second;
  Request r;
  r.id = id;
  r.operation = spec.operation;
  for (const auto& [key, value] : j.items()) {
    if (key == "id" || key == "cmd") continue;
    if (spec.bool_args.count(key)) {
      if (!value.is_boolean()) return fail(kCodeBadRequest, cmd + ": \"" + key + "\" must be true or false", id);
      (key == "wait" ? r.wait : key == "resume" ? r.resume : r.verify) = value.get<bool>();
      continue;
    }
    if (spec.int_args.count(key)) {
      if (!value.is_number_integer() || value.get<int64_t>() < 1 || value.get<int64_t>() > (1 << 30))
        return fail(kCodeBadRequest, cmd + ": \"" + key + "\" must be a positive integer", id);
      r.lines = static_cast<int>(value.get<int64_t>());
      continue;
    }
    if (!spec.string_args.count(key)) return fail(kCodeBadRequest, cmd + ": unexpected argument \"" + key + "\"", id);
    if (!value.is_string()) return fail(kCodeBadRequest, cmd + ": \"" + key + "\" must be a string", id);
    r.session = value.get<std::string>();
    Status ok = check_session_name(r.session);
    if (!ok) return fail(kCodeBadRequest, cmd + ": " + ok.error().message, id);
  }
  for (const auto& key : spec.required)
    if (!j.contains(key)) return fail(kCodeBadRequest, cmd + ": missing \"" + key + "\"", id);
  ParsedRequest p;
  p.request = std::move(r);
  return p;
}

std::string reply_ok(const nlohmann::json& id, const nlohmann::json& result) {
  nlohmann::json j = {{"id", id}, {"ok", true}, {"result", result}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string reply_error(const nlohmann::json& id, const std::string& code, const std::string& message) {
  nlohmann::json j = {{"id", id}, {"ok", false}, {"error", {{"code", code}, {"message", message}}}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string event_line(const std::string& name, const nlohmann::json& data) {
  nlohmann::json j = {{"event", name}, {"data", data}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

const char* protocol_code(const Error& error) {
  switch (error.code) {
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kParse:
      return kCodeBadRequest;
    default:
      return kCodeFailed;
  }
}

}  // namespace lscal::daemon
