#include "lscal/calib/image_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace lscal {

namespace {

const char* depth_name(int depth) {
  switch (depth) {
    case CV_8U: return "8-bit unsigned";
    case CV_8S: return "8-bit signed";
    case CV_16U: return "16-bit unsigned";
    case CV_16S: return "16-bit signed";
    case CV_32S: return "32-bit integer";
    case CV_32F: return "32-bit float";
    case CV_64F: return "64-bit float";
    default: return "unknown depth";
  }
}

bool ends_with(const std::vector<uchar>& b, std::initializer_list<uchar> tail) {
  if (b.size() < tail.size()) return false;
  return std::equal(tail.begin(), tail.end(), b.end() - static_cast<std::ptrdiff_t>(tail.size()));
}

// Decoders fill a truncated JPEG or PNG with grey and warn; a measurement must not see that.
Status check_complete(const std::vector<uchar>& b, const std::string& path) {
  static const uchar kPng[] = {0x89, 'P', 'N', 'G'};
  if (b.size() >= 4 && std::equal(kPng, kPng + 4, b.begin())) {
    // The last chunk is IEND: "IEND" + CRC.
    if (!ends_with(b, {'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82}))
      return Error(ErrorCode::kIo, path + ": truncated PNG (no IEND chunk at the end); copy the file again");
  } else if (b.size() >= 2 && b[0] == 0xFF && b[1] == 0xD8) {
    size_t end = b.size();
    while (end > 2 && b[end - 1] == 0) --end;  // some writers pad
    if (end < 2 || b[end - 2] != 0xFF || b[end - 1] != 0xD9)
      return Error(ErrorCode::kIo, path + ": truncated JPEG (no end-of-image marker); copy the file again");
  }
  return Status::ok();
}

}  // namespace

Status check_gray_image(const cv::Mat& image, const std::string& what) {
  if (image.empty() || image.rows <= 0 || image.cols <= 0) return Error(ErrorCode::kInvalidArgument, what + ": empty image");
  if (image.channels() != 1)
    return Error(ErrorCode::kInvalidArgument,
                 what + ": " + std::to_string(image.channels()) + " channels; a grey image is expected");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    return Error(ErrorCode::kInvalidArgument, what + ": wrong bit depth (" + depth_name(image.depth()) +
                                                  "); 8- or 16-bit unsigned data are expected");
  return Status::ok();
}

Expected<double> image_full_scale(const cv::Mat& image, int bit_depth, const std::string& what) {
  if (Status s = check_gray_image(image, what); !s) return s.error();
  if (image.depth() == CV_8U) {
    if (bit_depth != 0 && bit_depth != 8)
      return Error(ErrorCode::kInvalidArgument, what + ": wrong bit depth: 8-bit data but " +
                                                    std::to_string(bit_depth) + "-bit expected");
    return 255.0;
  }
  const int bits = bit_depth == 0 ? 16 : bit_depth;
  if (bits < 9 || bits > 16)
    return Error(ErrorCode::kInvalidArgument, what + ": wrong bit depth: 16-bit container but " +
                                                  std::to_string(bits) + "-bit expected");
  const double fs = (1 << bits) - 1.0;
  double mx = 0;
  cv::minMaxLoc(image, nullptr, &mx);
  if (mx > fs)
    return Error(ErrorCode::kInvalidArgument, what + ": wrong bit depth: values up to " + std::to_string(static_cast<int>(mx)) +
                                                  " exceed the " + std::to_string(bits) + "-bit range");
  return fs;
}

Expected<cv::Mat> read_gray_image(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error(ErrorCode::kIo, path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) return Error(ErrorCode::kIo, path + ": is a directory, not an image");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error(ErrorCode::kIo, path + ": cannot be opened for reading (permissions?)");
  std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) return Error(ErrorCode::kIo, path + ": zero-size file (an interrupted copy or capture?)");
  if (Status s = check_complete(bytes, path); !s) return s.error();
  cv::Mat img;
  try {
    img = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kParse, path + ": cannot be decoded as an image: " + e.what());
  }
  if (img.empty())
    return Error(ErrorCode::kParse, path + ": not a readable image (unknown format, or truncated/corrupt data)");
  if (img.depth() != CV_8U && img.depth() != CV_16U)
    return Error(ErrorCode::kInvalidArgument, path + ": wrong bit depth (" + depth_name(img.depth()) +
                                                  "); 8- or 16-bit unsigned images are expected");
  if (img.channels() == 3 || img.channels() == 4) {
    cv::Mat gray;
    cv::cvtColor(img, gray, img.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    img = gray;
  } else if (img.channels() != 1) {
    return Error(ErrorCode::kInvalidArgument, path + ": " + std::to_string(img.channels()) + " channels; grey or colour expected");
  }
  return img;
}

Status write_image(const std::string& path, const cv::Mat& image) {
  if (image.empty()) return Error(ErrorCode::kInvalidArgument, path + ": refusing to write an empty image");
  std::filesystem::path p(path);
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(p.extension().string().empty() ? ".png" : p.extension().string(), image, bytes))
      return Error(ErrorCode::kInvalidArgument, path + ": cannot encode the image in this format");
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kInvalidArgument, path + ": cannot encode the image: " + e.what());
  }
  return write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
}

Status write_file_atomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error(ErrorCode::kIo, tmp + ": cannot open for writing");
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n <= 0) {
      ::close(fd);
      std::remove(tmp.c_str());
      return Error(ErrorCode::kIo, tmp + ": write failed (disk full?)");
    }
    done += static_cast<size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (!synced) return Error(ErrorCode::kIo, tmp + ": fsync failed");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Error(ErrorCode::kIo, path + ": " + ec.message());
  return Status::ok();
}

}  // namespace lscal
