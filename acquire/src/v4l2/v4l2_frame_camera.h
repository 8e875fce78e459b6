// V4L2 frame camera by raw ioctl + mmap streaming (private to acquire/; built through factory.h).
// GREY and Y16 are delivered as they are, YUYV as its luma, MJPEG decoded to grey.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/frame_camera_device.h"

namespace lscal::acquire {

class V4l2FrameCamera final : public FrameCameraDevice {
 public:
  static Expected<std::unique_ptr<FrameCameraDevice>> create(const BackendSpec& spec);
  ~V4l2FrameCamera() override;

 protected:
  Status do_open() override;
  Expected<FrameCameraConfig> do_configure(const FrameCameraConfig& config) override;
  Status do_start() override;
  Status do_stop() override;
  Status do_close() override;

 private:
  V4l2FrameCamera(std::string name, std::string path) : FrameCameraDevice(std::move(name)), path_(std::move(path)) {}
  void dequeue_loop();
  Capture convert(const void* data, size_t bytes) const;
  void unmap_all();

  struct Mapping {
    void* start = nullptr;
    size_t length = 0;
  };
  const std::string path_;
  int fd_ = -1;
  FrameCameraConfig config_;
  unsigned bytes_per_line_ = 0;
  std::vector<Mapping> buffers_;
  std::atomic<bool> streaming_{false};
  std::thread dequeuer_;
};

}  // namespace lscal::acquire
