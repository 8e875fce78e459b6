// CaptureRecorder: what it writes is exactly the captures' bytes, in order, under the final
// name only after finish(); an abandoned recording stays a .partial file.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "lscal/acquire/capture_recorder.h"

namespace lscal::acquire {
namespace {

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Capture capture_of(int rows, int cols, int type, int seed) {
  Capture c;
  c.image = cv::Mat(rows, cols, type);
  cv::randu(c.image, cv::Scalar(seed), cv::Scalar(seed + 100));
  return c;
}

class Recorder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("lscal_recorder_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(Recorder, WritesEveryCaptureInOrderThenRenames) {
  const auto path = dir_ / "stream.raw";
  auto rec = CaptureRecorder::open(path);
  ASSERT_TRUE(rec) << rec.error().message;
  std::string want;
  // Page-sized images (O_DIRECT when aligned), then odd sizes (through the page cache), mixed.
  for (int k = 0; k < 12; ++k) {
    Capture c = k % 3 == 2 ? capture_of(3, 1000, CV_16UC1, k) : capture_of(2, 2048, CV_8UC1, k);
    want.append(reinterpret_cast<const char*>(c.image.data), c.image.total() * c.image.elemSize());
    ASSERT_TRUE((*rec)->record(c));
  }
  EXPECT_FALSE(std::filesystem::exists(path)) << "the final name appears only when finished";
  ASSERT_TRUE((*rec)->finish());
  EXPECT_EQ(read_all(path), want);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "stream.raw.partial"));
  EXPECT_EQ((*rec)->stats().recorded, 12u);
  EXPECT_EQ((*rec)->stats().bytes, want.size());
  EXPECT_FALSE((*rec)->record(capture_of(1, 16, CV_8UC1, 0))) << "a finished recording takes no more";
}

TEST_F(Recorder, AbandonedRecordingStaysPartialAndBadInputIsRefused) {
  {
    auto rec = CaptureRecorder::open(dir_ / "a.raw");
    ASSERT_TRUE(rec);
    ASSERT_TRUE((*rec)->record(capture_of(1, 64, CV_8UC1, 1)));
    Capture failed;
    failed.status = CaptureStatus::kMissingPackets;
    EXPECT_FALSE((*rec)->record(failed));
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "a.raw"));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "a.raw.partial"));
  auto nowhere = CaptureRecorder::open(dir_ / "missing" / "b.raw");
  ASSERT_FALSE(nowhere);
  EXPECT_NE(nowhere.error().message.find("missing/b.raw.partial"), std::string::npos) << nowhere.error().message;
}

}  // namespace
}  // namespace lscal::acquire
