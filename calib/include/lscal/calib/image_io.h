// Reading and writing images with checks: every failure names the file and says what is wrong
// (missing, empty, truncated, not an image, wrong bit depth), so that bad input never reaches the
// measurement code as an empty cv::Mat.
#pragma once

#include <string>

#include <opencv2/core/mat.hpp>

#include "lscal/calib/expected.h"

namespace lscal {

// An 8- or 16-bit single-channel image (colour is converted to grey). PNG, PGM/PPM, TIFF, JPEG.
Expected<cv::Mat> read_gray_image(const std::string& path);

// Writes atomically (temporary file, fsync, rename). PNG keeps 16-bit data.
Status write_image(const std::string& path, const cv::Mat& image);

// Writes any file atomically (temporary file, fsync, rename): a crash never leaves half a file.
Status write_file_atomically(const std::string& path, const std::string& bytes);

// Checks an in-memory image: non-empty, single channel, 8- or 16-bit; `what` names it in errors.
Status check_gray_image(const cv::Mat& image, const std::string& what);

// Full-scale value for an image: 255 for CV_8U; for CV_16U (1 << bit_depth) - 1 with bit_depth 16
// unless given (12-bit data in a 16-bit container). Fails for values above full scale.
Expected<double> image_full_scale(const cv::Mat& image, int bit_depth, const std::string& what);

}  // namespace lscal
