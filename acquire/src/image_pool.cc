#include "image_pool.h"

namespace lscal::acquire {

namespace {
constexpr size_t kPage = 4096;

// A rows x cols image whose first pixel is page-aligned (so that CaptureRecorder can write it
// with O_DIRECT), sharing the reference count of the larger allocation it lives in, as an ROI does.
cv::Mat page_aligned(int rows, int cols, int type) {
  const size_t bytes = static_cast<size_t>(rows) * static_cast<size_t>(cols) * CV_ELEM_SIZE(type);
  cv::Mat raw(1, static_cast<int>(bytes + kPage), CV_8UC1, cv::Scalar(0));  // zeroed: pages mapped now
  const size_t offset = (kPage - reinterpret_cast<uintptr_t>(raw.data) % kPage) % kPage;
  cv::Mat image(rows, cols, type, raw.data + offset);
  image.u = raw.u;
  image.allocator = raw.allocator;
  image.datastart = raw.datastart;
  image.dataend = image.data + bytes;
  image.flags &= ~cv::Mat::SUBMATRIX_FLAG;
  CV_XADD(&raw.u->refcount, 1);
  return image;  // `raw` drops its reference: the image holds the allocation
}
}  // namespace

ImagePool::ImagePool(int rows, int cols, int type, size_t capacity) {
  images_.reserve(capacity);
  for (size_t i = 0; i < capacity; ++i) images_.push_back(page_aligned(rows, cols, type));
}

cv::Mat ImagePool::take() {
  for (size_t tried = 0; tried < images_.size(); ++tried) {
    cv::Mat& m = images_[next_];
    next_ = (next_ + 1) % images_.size();
    // Other threads only ever decrement this count (they drop their copies); 1 means nobody but
    // the pool holds the image, so nobody can take a new reference while it is refilled.
    if (CV_XADD(&m.u->refcount, 0) == 1) return m;
  }
  ++misses_;
  return images_.empty() ? cv::Mat() : page_aligned(images_.front().rows, images_.front().cols, images_.front().type());
}

}  // namespace lscal::acquire
