// lscald and lscalctl as child processes, for the integration tests (lscald_test.cc,
// fault_test.cc, security_test.cc).
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "lscal/daemon/control_client.h"

namespace lscal::daemon::testing {

struct ProcessRun {
  int exit_code = -1;
  std::string output;  // stdout + stderr
};

inline ProcessRun run(const std::string& command) {
  ProcessRun r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class DaemonProcess {
 public:
  // `append_log`: keep what earlier runs wrote to `log` (restarts on the same state directory).
  DaemonProcess(const std::filesystem::path& config, const std::filesystem::path& log, bool append_log = false) {
    pid_ = ::fork();
    if (pid_ == 0) {
      FILE* f = std::freopen(log.c_str(), append_log ? "a" : "w", stderr);
      (void)f;
      ::execl(LSCALD_PATH, LSCALD_PATH, "--config", config.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~DaemonProcess() { stop(); }
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  // Waits until the control socket answers (or the process died).
  bool wait_ready(const std::filesystem::path& socket, int seconds = 30) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if (ControlClient::connect(socket)) return true;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  int stop() { return end_with(SIGTERM); }
  // SIGKILL: no cleanup of any kind, as a power cut would leave the files.
  int kill9() { return end_with(SIGKILL); }
  pid_t pid() const { return pid_; }

 private:
  int end_with(int sig) {
    if (pid_ <= 0) return exit_code_;
    ::kill(pid_, sig);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : (WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1);
    return exit_code_;
  }
  pid_t pid_ = -1;
  int exit_code_ = -1;
};

inline std::string ctl(const std::filesystem::path& socket) {
  return std::string(LSCALCTL_PATH) + " --socket " + socket.string() + " --json ";
}

// The first line of lscalctl's output, parsed (an empty object when it is not JSON).
inline nlohmann::json reply_of(const ProcessRun& r) {
  auto j = nlohmann::json::parse(r.output.substr(0, r.output.find('\n')), nullptr, false);
  return j.is_discarded() ? nlohmann::json::object() : j;
}

}  // namespace lscal::daemon::testing
