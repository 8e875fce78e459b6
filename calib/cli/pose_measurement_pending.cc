// Stand-in used only while the image-measurement work (frame_measurement.h, line_measurement.h)
// is not in this tree; calib/cli/CMakeLists.txt picks pose_measurement.cc as soon as it is.
// Sessions whose detections are already cached still calibrate.
#include "pose_measurement.h"

namespace lscal::cli {

std::string detector_key(const PoseMeasurementSettings& settings) {
  return std::string("markers:v1,edges:v1,order:") + (settings.l1_at_high_v ? "high" : "low");
}

Expected<CachedDetections> measure_pose(const Session&, const PoseRecord& pose, const PoseMeasurementSettings&) {
  return Error(ErrorCode::kUnavailable, "pose '" + pose.id +
                                            "': this lscal build has no image measurement (frame_measurement / "
                                            "line_measurement); only poses with cached detections can be calibrated");
}

}  // namespace lscal::cli
