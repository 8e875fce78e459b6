// lscalctl: the control client of lscald.
//
//   lscalctl [--socket PATH] [--json] [--timeout SECONDS] COMMAND [ARGS]
//     status | new-session NAME [--resume] [--verify] | capture [--no-wait] | discard-last | calibrate [--no-wait]
//     verify [--no-wait] | scan [--lines N] [--no-wait]
//     result [SESSION] | watch [--count N] | replay SESSION | view | web-token | shutdown
//
// Prints the daemon's reply (JSON, indented; --json: one line). Exit codes: exit_codes.h (CtlExit).
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "lscal/daemon/control_client.h"
#include "lscal/daemon/exit_codes.h"
#include "lscal/daemon/protocol.h"

namespace {

using lscal::daemon::CtlExit;

constexpr const char* kUsage =
    "usage: lscalctl [--socket PATH] [--json] [--timeout SECONDS] COMMAND [ARGS]\n"
    "commands:\n"
    "  status                  the daemon's state, session, last pose, guidance\n"
    "  new-session NAME [--resume] [--verify]\n"
    "                          start recording a session (NAME: [A-Za-z0-9_.-]); --resume: append\n"
    "                          to the existing session NAME (after a restart); --verify: a verify\n"
    "                          session, each accepted pose (capture or button) is verified\n"
    "  capture [--no-wait]     take one stereo pair; prints its quality and the guidance\n"
    "  discard-last            leave the last pose out of the calibration\n"
    "  calibrate [--no-wait]   calibrate the current session now\n"
    "  scan [--lines N] [--no-wait]\n"
    "                          record a scan of the moving target into the session (N lines; default\n"
    "                          the config's scan.lines); prints its lines, losses by cause, frames\n"
    "                          (triggered, or paired by timestamp with the largest skew), the line\n"
    "                          camera's transport counters, and whether it was usable for the\n"
    "                          motion, with how to move the target (a one-line summary on stderr)\n"
    "  verify [--no-wait]      test the session's poses against the rig file's calibration (pass:\n"
    "                          exit 0, recalibrate: 6, cannot test: 7)\n"
    "  result [SESSION]        the last calibration result\n"
    "  watch [--count N]       print live events (N of them, or until interrupted)\n"
    "  replay SESSION          run a recorded session through the daemon again\n"
    "  view                    the last pose as the web console draws it (markers, cut, profile; JSON)\n"
    "  web-token               the web console's operator token and address\n"
    "  shutdown                stop the daemon\n";

int usage(const std::string& why) {
  std::cerr << "lscalctl: " << why << "\n" << kUsage;
  return lscal::daemon::kCtlUsage;
}

// The one place a reply becomes an exit code.
int exit_code(const nlohmann::json& reply) {
  if (reply.value("ok", false)) {
    const auto& r = reply["result"];
    if (r.is_object() && r.contains("quality_passed") && r["quality_passed"].is_boolean() && !r["quality_passed"].get<bool>())
      return lscal::daemon::kCtlQualityFailed;
    // A scan that cannot give the motion (target not seen, rotation, speed not constant).
    if (r.is_object() && r.contains("usable") && r["usable"].is_boolean() && !r["usable"].get<bool>())
      return lscal::daemon::kCtlQualityFailed;
    if (r.is_object() && r.contains("verdict") && r["verdict"].is_string()) {
      if (r["verdict"] == "recalibrate") return lscal::daemon::kCtlRecalibrate;
      if (r["verdict"] == "cannot-test") return lscal::daemon::kCtlCannotTest;
    }
    return lscal::daemon::kCtlOk;
  }
  const std::string code = reply.contains("error") ? reply["error"].value("code", "") : "";
  if (code == lscal::daemon::kCodeRefused) return lscal::daemon::kCtlRefused;
  if (code == lscal::daemon::kCodeBadRequest || code == lscal::daemon::kCodeUnknownCommand || code == lscal::daemon::kCodeTooLong)
    return lscal::daemon::kCtlUsage;
  return lscal::daemon::kCtlFailed;
}

int transport_error(const lscal::Error& e) {
  std::cerr << "lscalctl: " << e.message << "\n";
  return e.code == lscal::ErrorCode::kUnavailable ? lscal::daemon::kCtlNoDaemon : lscal::daemon::kCtlFailed;
}

}  // namespace

int main(int argc, char** argv) {
  std::string socket = std::getenv("LSCAL_SOCKET") ? std::getenv("LSCAL_SOCKET") : "/run/lscal/lscald.sock";
  bool one_line = false;
  double timeout_s = 600.0;
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--socket" && i + 1 < argc) socket = argv[++i];
    else if (a == "--json") one_line = true;
    else if (a == "--timeout" && i + 1 < argc) timeout_s = std::atof(argv[++i]);
    else if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else args.push_back(a);
  }
  if (args.empty()) return usage("missing COMMAND");
  if (!(timeout_s > 0)) return usage("--timeout must be > 0");
  const std::string command = args[0];
  if (!lscal::daemon::parse_command(command)) return usage("unknown command '" + command + "'");

  nlohmann::json request = {{"cmd", command}};
  int watch_count = -1;
  bool wait = true;
  for (size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--no-wait" && (command == "capture" || command == "calibrate" || command == "replay" || command == "verify" || command == "scan"))
      wait = false;
    else if (a == "--lines" && command == "scan" && i + 1 < args.size()) {
      const std::string n = args[++i];
      char* end = nullptr;
      const long v = std::strtol(n.c_str(), &end, 10);
      if (n.empty() || *end != '\0' || v < 1 || v > (1L << 30)) return usage("scan: --lines must be a positive integer, not '" + n + "'");
      request["lines"] = v;
    }
    else if (a == "--resume" && command == "new-session") request["resume"] = true;
    else if (a == "--verify" && command == "new-session") request["verify"] = true;
    else if (a == "--count" && command == "watch" && i + 1 < args.size()) watch_count = std::atoi(args[++i].c_str());
    else if ((command == "new-session") && !request.contains("name")) request["name"] = a;
    else if ((command == "replay" || command == "result") && !request.contains("session")) request["session"] = a;
    else return usage(command + ": unexpected argument '" + a + "'");
  }
  if (command == "new-session" && !request.contains("name")) return usage("new-session needs NAME");
  if (command == "replay" && !request.contains("session")) return usage("replay needs SESSION");
  if (command == "capture" || command == "calibrate" || command == "replay" || command == "verify" || command == "scan") request["wait"] = wait;

  auto client = lscal::daemon::ControlClient::connect(socket);
  if (!client) return transport_error(client.error());
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  auto reply = client->call(request, timeout);
  if (!reply) return transport_error(reply.error());
  const int indent = one_line ? -1 : 2;
  if (command == "web-token" && !one_line && reply->value("ok", false)) {
    // The token alone on stdout (to paste into the login form, or for scripts); where, on stderr.
    std::cout << (*reply)["result"].value("token", "") << std::endl;
    std::cerr << "web console: " << (*reply)["result"].value("url", "") << std::endl;
    return 0;
  }
  if (command != "watch" || !(*reply).value("ok", false)) {
    std::cout << reply->dump(indent) << std::endl;
    // A scan in one line (stderr, beside the JSON): lines and losses by cause, frames and how
    // they were paired, the line camera's transport counters; then the guidance.
    const auto& r = (*reply)["result"];
    if (command == "scan" && !one_line && reply->value("ok", false) && r.is_object() && r.contains("summary")) {
      std::cerr << r.value("summary", "") << std::endl;
      if (r.contains("motion") && r["motion"].is_object()) std::cerr << r["motion"].value("advice", "") << std::endl;
    }
    return exit_code(*reply);
  }
  for (int n = 0; watch_count < 0 || n < watch_count; ++n) {
    auto m = client->read_message(std::chrono::hours(24 * 365));
    if (!m) return transport_error(m.error());
    std::cout << m->dump(one_line ? -1 : 2) << std::endl;
  }
  return 0;
}
