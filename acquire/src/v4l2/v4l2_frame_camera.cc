#include "v4l2/v4l2_frame_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include <opencv2/imgcodecs.hpp>

#include "errno_text.h"

namespace lscal::acquire {

namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

uint32_t fourcc(FramePixelFormat f) {
  switch (f) {
    case FramePixelFormat::kGrey: return V4L2_PIX_FMT_GREY;
    case FramePixelFormat::kY16: return V4L2_PIX_FMT_Y16;
    case FramePixelFormat::kYuyv: return V4L2_PIX_FMT_YUYV;
    case FramePixelFormat::kMjpeg: return V4L2_PIX_FMT_MJPEG;
  }
  return 0;
}

std::string fourcc_text(uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[static_cast<size_t>(i)] = static_cast<char>((f >> (8 * i)) & 0xff);
  return s;
}

}  // namespace

Expected<std::unique_ptr<FrameCameraDevice>> V4l2FrameCamera::create(const BackendSpec& spec) {
  auto path = spec.settings.string("device");
  if (!path) return path.error();
  return std::unique_ptr<FrameCameraDevice>(new V4l2FrameCamera(spec.role + " (v4l2 " + *path + ")", *path));
}

V4l2FrameCamera::~V4l2FrameCamera() { (void)close(); }

Status V4l2FrameCamera::do_open() {
  fd_ = ::open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    return Error(errno == ENOENT ? ErrorCode::kNotFound : ErrorCode::kUnavailable,
                 "setting 'device': cannot open " + path_ + ": " + errno_text() + " (v4l2-ctl --list-devices lists them)");
  }
  v4l2_capability cap{};
  if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) != 0) {
    const std::string why = errno_text();
    (void)do_close();
    return Error(ErrorCode::kUnavailable, "setting 'device': " + path_ + " is not a V4L2 device (QUERYCAP: " + why + ")");
  }
  const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0 || (caps & V4L2_CAP_STREAMING) == 0) {
    (void)do_close();
    return Error(ErrorCode::kUnavailable, "setting 'device': " + path_ + " (" +
                                              reinterpret_cast<const char*>(cap.driver) +
                                              ") is not a streaming video capture device");
  }
  return Status::ok();
}

Expected<FrameCameraConfig> V4l2FrameCamera::do_configure(const FrameCameraConfig& c) {
  if (c.external_trigger) {
    // V4L2 has no standard trigger control; vendor controls would go here.
    return Error(ErrorCode::kUnavailable, "setting 'external_trigger': " + path_ +
                                              " offers no external trigger: use external_trigger: false (free "
                                              "running; the frame nearest each trigger is chosen)");
  }
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<uint32_t>(c.width);
  fmt.fmt.pix.height = static_cast<uint32_t>(c.height);
  fmt.fmt.pix.pixelformat = fourcc(c.pixel_format);
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) return Error(ErrorCode::kUnavailable, "VIDIOC_S_FMT failed: " + errno_text());
  FrameCameraConfig got = c;
  got.width = static_cast<int>(fmt.fmt.pix.width);
  got.height = static_cast<int>(fmt.fmt.pix.height);
  auto chosen = parse_frame_pixel_format(fourcc_text(fmt.fmt.pix.pixelformat));
  if (!chosen) {
    return Error(ErrorCode::kUnavailable, "setting 'pixel_format': " + path_ + " does not offer " +
                                              to_string(c.pixel_format) + " (it chose " +
                                              fourcc_text(fmt.fmt.pix.pixelformat) + ")");
  }
  got.pixel_format = *chosen;
  bytes_per_line_ = fmt.fmt.pix.bytesperline;
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) != 0) {
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator = static_cast<uint32_t>(std::lround(c.frame_rate_hz * 1000.0));
    if (xioctl(fd_, VIDIOC_S_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator != 0) {
      got.frame_rate_hz = static_cast<double>(parm.parm.capture.timeperframe.denominator) /
                          parm.parm.capture.timeperframe.numerator;
    }
  }
  config_ = got;
  return got;
}

Status V4l2FrameCamera::do_start() {
  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(config_.buffer_count);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) != 0 || req.count < 2)
    return Error(ErrorCode::kUnavailable, "VIDIOC_REQBUFS (mmap) failed: " + errno_text());
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &b) != 0) {
      unmap_all();
      return Error(ErrorCode::kUnavailable, "VIDIOC_QUERYBUF failed: " + errno_text());
    }
    void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (p == MAP_FAILED) {
      unmap_all();
      return Error(ErrorCode::kUnavailable, "mmap of buffer " + std::to_string(i) + " failed: " + errno_text());
    }
    buffers_.push_back({p, b.length});
    if (xioctl(fd_, VIDIOC_QBUF, &b) != 0) {
      unmap_all();
      return Error(ErrorCode::kUnavailable, "VIDIOC_QBUF failed: " + errno_text());
    }
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) != 0) {
    unmap_all();
    return Error(ErrorCode::kUnavailable, "VIDIOC_STREAMON failed: " + errno_text());
  }
  streaming_ = true;
  dequeuer_ = std::thread([this] { dequeue_loop(); });
  return Status::ok();
}

Status V4l2FrameCamera::do_stop() {
  streaming_ = false;
  if (dequeuer_.joinable()) dequeuer_.join();
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  const bool off = xioctl(fd_, VIDIOC_STREAMOFF, &type) == 0;
  const std::string why = off ? "" : errno_text();
  unmap_all();
  if (!off) return Error(ErrorCode::kUnavailable, "VIDIOC_STREAMOFF failed: " + why);
  return Status::ok();
}

void V4l2FrameCamera::unmap_all() {
  for (const Mapping& m : buffers_) munmap(m.start, m.length);
  buffers_.clear();
  v4l2_requestbuffers req{};
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  (void)xioctl(fd_, VIDIOC_REQBUFS, &req);  // count 0 frees the driver's buffers
}

Status V4l2FrameCamera::do_close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  return Status::ok();
}

Capture V4l2FrameCamera::convert(const void* data, size_t bytes) const {
  Capture c;
  const int w = config_.width, h = config_.height;
  const auto* src = static_cast<const uint8_t*>(data);
  auto need = [&](size_t n) {
    if (bytes >= n) return true;
    c.status = CaptureStatus::kSizeMismatch;
    c.detail = std::to_string(bytes) + " bytes, expected " + std::to_string(n);
    return false;
  };
  const size_t stride = bytes_per_line_;
  switch (config_.pixel_format) {
    case FramePixelFormat::kGrey:
    case FramePixelFormat::kY16: {
      const int bpp = config_.pixel_format == FramePixelFormat::kGrey ? 1 : 2;
      const size_t row = stride != 0 ? stride : static_cast<size_t>(w * bpp);
      if (!need(row * static_cast<size_t>(h - 1) + static_cast<size_t>(w * bpp))) return c;
      cv::Mat view(h, w, bpp == 1 ? CV_8UC1 : CV_16UC1, const_cast<uint8_t*>(src), row);
      c.image = view.clone();
      return c;
    }
    case FramePixelFormat::kYuyv: {
      const size_t row = stride != 0 ? stride : static_cast<size_t>(w * 2);
      if (!need(row * static_cast<size_t>(h - 1) + static_cast<size_t>(w * 2))) return c;
      c.image.create(h, w, CV_8UC1);
      for (int r = 0; r < h; ++r) {
        const uint8_t* in = src + row * static_cast<size_t>(r);
        uint8_t* out = c.image.ptr<uint8_t>(r);
        for (int x = 0; x < w; ++x) out[x] = in[2 * x];  // Y0 U Y1 V: luma at even bytes
      }
      return c;
    }
    case FramePixelFormat::kMjpeg: {
      cv::Mat jpeg(1, static_cast<int>(bytes), CV_8UC1, const_cast<uint8_t*>(src));
      c.image = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
      if (c.image.empty()) {
        c.status = CaptureStatus::kFailed;
        c.detail = "MJPEG frame did not decode";
      }
      return c;
    }
  }
  return c;
}

void V4l2FrameCamera::dequeue_loop() {
  while (streaming_) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = poll(&p, 1, 100);
    if (ready <= 0) continue;
    if ((p.revents & (POLLERR | POLLHUP)) != 0) {
      report_control_lost(Error(ErrorCode::kUnavailable, path_ + " reported an error (device unplugged?)"));
      return;
    }
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
      if (errno == EAGAIN) continue;
      if (errno == ENODEV) {
        report_control_lost(Error(ErrorCode::kUnavailable, path_ + " disappeared"));
        return;
      }
      continue;
    }
    Capture c;
    if ((b.flags & V4L2_BUF_FLAG_ERROR) != 0) {
      c.status = CaptureStatus::kFailed;
      c.detail = "driver flagged the buffer as corrupted";
    } else {
      c = convert(buffers_[b.index].start, b.bytesused);
    }
    c.sequence = b.sequence;
    const int64_t ts = static_cast<int64_t>(b.timestamp.tv_sec) * 1000000000 + static_cast<int64_t>(b.timestamp.tv_usec) * 1000;
    // A frame's timestamps are its start of exposure (capture.h). The driver stamps that
    // (V4L2_BUF_FLAG_TSTAMP_SRC_SOE, e.g. uvcvideo) or, by default, the end of the frame (EOF: its
    // last row received), taken as one frame period later: a streaming sensor reads a frame out over
    // about its frame period. Without monotonic stamps the arrival stands for the end of the frame.
    const bool monotonic = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    const bool start_of_exposure = monotonic && (b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
    const int64_t readout_ns = config_.frame_rate_hz > 0 ? static_cast<int64_t>(1e9 / config_.frame_rate_hz) : 0;
    c.device_timestamp_ns = start_of_exposure ? ts : ts - readout_ns;
    c.host_timestamp_ns = monotonic ? c.device_timestamp_ns : monotonic_now_ns() - readout_ns;
    (void)xioctl(fd_, VIDIOC_QBUF, &b);
    deliver(std::move(c));
  }
}

}  // namespace lscal::acquire
