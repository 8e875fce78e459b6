// Preallocated capture images, reused once the consumer has dropped every cv::Mat that shares
// one (OpenCV's reference count is back to the pool's own). A receive thread that copies each
// buffer into a fresh cv::Mat page-faults its way through new memory on every capture (2 MiB for
// 2048x1024); a recycled image is already mapped. If the consumer keeps more images than the
// pool holds (a session keeping its captures), new ones are allocated, never waited for.
#pragma once

#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

namespace lscal::acquire {

class ImagePool {
 public:
  // `capacity` images of rows x cols x type, allocated (and touched) up front.
  ImagePool(int rows, int cols, int type, size_t capacity);
  // A free pooled image, or a freshly allocated one when all are in use. One thread at a time.
  cv::Mat take();
  size_t capacity() const { return images_.size(); }
  size_t misses() const { return misses_; }  // takes that found no free image

 private:
  std::vector<cv::Mat> images_;
  size_t next_ = 0;
  size_t misses_ = 0;
};

}  // namespace lscal::acquire
