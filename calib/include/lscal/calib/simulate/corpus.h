// An independent image corpus: stereo pairs made by a second image-formation path that shares no
// rasterisation code with render.h and departs from lscal's detector models the ways real optics
// and sensors do, written as sessions that follow docs/session-format.md, with their ground truth.
//
// The frame image is formed in the image plane: every shape of the scene (sheet, triangles, marker
// squares, an occluding hand) is projected forward through the OpenCV lens model as a densely
// subdivided polygon, and rasterised by winding-number accumulation, either as exact cell areas or
// as point samples. (render.h instead maps every pixel's corners back onto the target.) The line
// capture is formed from the analytic cut of the view plane with those shapes. Formations:
//   kExactGaussian   each pixel the exact integral of the Gaussian-blurred ideal image (blur before
//                    sampling; the frame on a 1/q-pixel area grid, the line in closed form)
//   kBlurAfterPixel  exact pixel areas, then a Gaussian sampled on the pixel grid (blur after
//                    integration: the edge-spread function is not the detectors' model)
//   kSupersampled    q x q point samples per pixel (q along the line), then the sampled Gaussian:
//                    edge positions quantised to 1/q pixel, biased where edges run near the grid
//   kDefocusDisk     the exact integral of the ideal image blurred by a uniform disk (a defocused
//                    lens): not a Gaussian at all
// then shot noise (Poisson, in electrons), read noise (electrons), quantisation to `bits`
// significant bits stored in an 8- or 16-bit container (12-bit data in 16-bit PNGs, as Mono12
// cameras deliver them). Pixel centres at integer coordinates; pixel i covers [i - 1/2, i + 1/2].
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/rigid.h"
#include "lscal/calib/model/observations.h"
#include "lscal/calib/simulate/simulation.h"

namespace lscal {

enum class ImageFormation { kExactGaussian, kBlurAfterPixel, kSupersampled, kDefocusDisk };
const char* to_string(ImageFormation formation);

// How one camera forms its image.
struct CorpusImaging {
  ImageFormation formation = ImageFormation::kExactGaussian;
  double blur_px = 1.0;        // Gaussian sigma, or the disk's radius (kDefocusDisk)
  int subsamples = 4;          // q: area grid (exact, disk) or point samples (supersampled) per pixel and axis
  double full_well_electrons = 20000;  // at full scale
  double read_noise_electrons = 20;
  int bits = 8;                // significant bits: 8 (8-bit container) or 10..16 (16-bit container)
  double white = 0.8, black = 0.07, background = 0.3;  // fractions of full scale
  double illumination_gradient = 0.0;  // relative change across the image (along u / along v)

  Status check() const;
  double full_scale() const { return (1 << bits) - 1.0; }
};

// Something in front of the pattern (the operator's hand): a simple polygon in pattern
// coordinates (metres, on the pattern plane) of uniform brightness.
struct Occluder {
  std::vector<Eigen::Vector2d> polygon;
  double level = 0.45;  // fraction of full scale
};

// A frame image of the pattern: frame.width x frame.height, CV_8U (bits 8) or CV_16U.
Expected<cv::Mat> corpus_render_frame(const FrameCamera& camera, const Pattern& pattern, const Rigid3d& frame_from_pattern,
                                      const std::vector<Occluder>& occluders, const CorpusImaging& imaging, uint64_t seed);

// A line-scan capture of a static pattern: `lines` x sensor_pixels, each line with its own noise.
Expected<cv::Mat> corpus_render_line(const LineScanCamera& camera, const Pattern& pattern, const Rigid3d& frame_from_pattern,
                                     const std::vector<Occluder>& occluders, int lines, const CorpusImaging& imaging,
                                     uint64_t seed);

// The noise-free image before the sensor (fraction of full scale, CV_64F), for tests.
Expected<cv::Mat> corpus_frame_radiance(const FrameCamera& camera, const Pattern& pattern, const Rigid3d& frame_from_pattern,
                                        const std::vector<Occluder>& occluders, const CorpusImaging& imaging);
Expected<std::vector<double>> corpus_line_radiance(const LineScanCamera& camera, const Pattern& pattern,
                                                   const Rigid3d& frame_from_pattern, const std::vector<Occluder>& occluders,
                                                   const CorpusImaging& imaging);

// The kinds of scene the corpus holds (docs/method.md, "Images lscal did not render").
enum class CorpusKind {
  kExact,         // kExactGaussian, Gaussian blur, paper-like rig
  kBlurAfter,     // kBlurAfterPixel
  kSupersampled,  // kSupersampled, 4 x 4 points per pixel
  kDefocus,       // kDefocusDisk
  kRotated,       // line camera turned ~90 deg about its axis against the frame camera, converging;
                  // line-scan k1 up to 0.1, strong frame distortion; exact formation
  kBits12,        // 12-bit data in 16-bit PNGs (line always; frame in every other session)
  kHiddenMarker,  // one pose with a marker hidden by the operator's hand
};
const std::vector<CorpusKind>& all_corpus_kinds();
const char* to_string(CorpusKind kind);
Expected<CorpusKind> parse_corpus_kind(const std::string& name);

struct CorpusPose {
  std::string id;
  Rigid3d frame_from_pattern;
  std::vector<Occluder> occluders;
  std::vector<int> hidden_markers;  // ids under an occluder
};

struct CorpusSession {
  CorpusKind kind = CorpusKind::kExact;
  uint64_t seed = 1;
  uint64_t noise_seed = 0;           // the images' noise; 0: from `seed` (a study of the noise alone
                                     // keeps the scene and changes this)
  std::string description;
  SimulatedRig rig;                  // the truth
  CorpusImaging frame_imaging, line_imaging;
  int lines_per_capture = 16;
  std::vector<CorpusPose> poses;
};

// Size of the random sessions: the default is what the study uses; `small()` what is committed
// under tests/data/sessions/ (a small frame camera, few lines, six poses).
struct CorpusSize {
  int frame_width = 1280, frame_height = 960;
  int poses_min = 8, poses_max = 12;
  int lines = 16;
  static CorpusSize small();
};

// A random session of `kind` (rig, lens, noise, blur, poses), the same for the same seed. The
// poses keep every marker in the frame image and every edge on the sensor, and spread the edges
// over the sensor on both sides of v0.
Expected<CorpusSession> random_corpus_session(CorpusKind kind, uint64_t seed, const CorpusSize& size = {});

// Writes `directory` (which must not exist) as a session (docs/session-format.md) plus
// truth.json: the rig, every pattern pose, the exact marker pixels (hidden ones listed apart) and
// edge coordinates, and how the images were formed.
Status write_corpus_session(const CorpusSession& session, const std::filesystem::path& directory);

// Exact observations of a pose: markers in front of the frame camera and not hidden (sigma 0),
// and the 2n edges.
Expected<ViewObservations> corpus_truth(const CorpusSession& session, const CorpusPose& pose);

}  // namespace lscal
