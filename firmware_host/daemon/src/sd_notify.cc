#include "lscal/daemon/sd_notify.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace lscal::daemon {

Notifier Notifier::from_environment() {
  Notifier n;
  const char* socket_path = std::getenv("NOTIFY_SOCKET");
  if (socket_path && *socket_path && (socket_path[0] == '/' || socket_path[0] == '@') &&
      std::strlen(socket_path) < sizeof(sockaddr_un::sun_path)) {
    n.address_ = socket_path;
    if (n.address_[0] == '@') n.address_[0] = '\0';
    n.fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);  // never block the loop on systemd
  }
  const char* usec = std::getenv("WATCHDOG_USEC");
  const char* pid = std::getenv("WATCHDOG_PID");
  const bool for_us = !pid || std::strtol(pid, nullptr, 10) == static_cast<long>(::getpid());
  if (usec && for_us) {
    char* end = nullptr;
    const long long v = std::strtoll(usec, &end, 10);
    if (end && *end == '\0' && v > 0) n.watchdog_ = std::chrono::microseconds(v);
  }
  return n;
}

Notifier::Notifier(Notifier&& other) noexcept
    : fd_(other.fd_), address_(std::move(other.address_)), watchdog_(other.watchdog_) {
  other.fd_ = -1;
}

Notifier& Notifier::operator=(Notifier&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    address_ = std::move(other.address_);
    watchdog_ = other.watchdog_;
    other.fd_ = -1;
  }
  return *this;
}

Notifier::~Notifier() {
  if (fd_ >= 0) ::close(fd_);
}

Status Notifier::send(const std::string& message) const {
  if (fd_ < 0) return Status::ok();
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, address_.data(), address_.size());
  const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size());
  const ssize_t n = ::sendto(fd_, message.data(), message.size(), MSG_NOSIGNAL | MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&addr), len);
  if (n < 0) return Error(ErrorCode::kIo, std::string("sd_notify: ") + std::strerror(errno));
  return Status::ok();
}

}  // namespace lscal::daemon
