#include "lscal/daemon/control_client.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "lscal/acquire/capture.h"

namespace lscal::daemon {

Expected<ControlClient> ControlClient::connect(const std::filesystem::path& socket) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string path = socket.string();
  if (path.size() >= sizeof addr.sun_path) return Error(ErrorCode::kInvalidArgument, path + ": socket path too long");
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error(ErrorCode::kIo, std::string("socket: ") + std::strerror(errno));
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    return Error(ErrorCode::kUnavailable, "cannot connect to lscald at " + path + ": " + why +
                                              " (is the daemon running? set --socket or LSCAL_SOCKET)");
  }
  return ControlClient(fd);
}

ControlClient::ControlClient(ControlClient&& other) noexcept
    : fd_(other.fd_), buffer_(std::move(other.buffer_)), next_id_(other.next_id_) {
  other.fd_ = -1;
}

ControlClient& ControlClient::operator=(ControlClient&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    buffer_ = std::move(other.buffer_);
    next_id_ = other.next_id_;
    other.fd_ = -1;
  }
  return *this;
}

ControlClient::~ControlClient() {
  if (fd_ >= 0) ::close(fd_);
}

Status ControlClient::send_line(const std::string& line) {
  std::string data = line;
  if (data.empty() || data.back() != '\n') data += '\n';
  size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd_, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Error(ErrorCode::kIo, std::string("send to lscald: ") + std::strerror(errno));
    sent += static_cast<size_t>(n);
  }
  return Status::ok();
}

Expected<nlohmann::json> ControlClient::read_message(std::chrono::milliseconds timeout) {
  const int64_t deadline = acquire::monotonic_now_ns() + timeout.count() * 1000000;
  while (true) {
    const size_t pos = buffer_.find('\n');
    if (pos != std::string::npos) {
      const std::string line = buffer_.substr(0, pos);
      buffer_.erase(0, pos + 1);
      nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_discarded()) return Error(ErrorCode::kParse, "lscald sent a line that is not JSON: " + line);
      return j;
    }
    const int64_t left_ms = (deadline - acquire::monotonic_now_ns()) / 1000000;
    if (left_ms <= 0) return Error(ErrorCode::kTimeout, "no answer from lscald within " + std::to_string(timeout.count()) + " ms");
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left_ms));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    char buf[8192];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n == 0) return Error(ErrorCode::kUnavailable, "lscald closed the connection");
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == ECONNRESET) return Error(ErrorCode::kUnavailable, "lscald closed the connection");
      return Error(ErrorCode::kIo, std::string("read from lscald: ") + std::strerror(errno));
    }
    buffer_.append(buf, static_cast<size_t>(n));
  }
}

Expected<nlohmann::json> ControlClient::call(nlohmann::json request, std::chrono::milliseconds timeout) {
  const int id = next_id_++;
  request["id"] = id;
  if (Status s = send_line(request.dump()); !s) return s.error();
  while (true) {
    auto m = read_message(timeout);
    if (!m) return m;
    if (m->contains("event")) continue;
    if (m->contains("id") && (*m)["id"] == id) return m;
    if (m->contains("ok")) return m;  // an error the daemon could not tie to our id
  }
}

}  // namespace lscal::daemon
