// Image measurement of one session pose for `lscal calibrate`: markers and pose from the frame
// image (frame_measurement.h), the 2n edges and the mean profile from the line-scan capture
// (line_measurement.h), as the CachedDetections stored in the session.
#pragma once

#include <string>

#include "lscal/calib/session.h"

namespace lscal::cli {

struct PoseMeasurementSettings {
  bool l1_at_high_v = false;  // which end of the sensor sees L1 (the rig's geometry decides)
};

// Identifies the detector and its settings; a cache entry with another key is stale.
std::string detector_key(const PoseMeasurementSettings& settings);

// Fails with kUnavailable when this build has no image measurement; a pose whose images cannot be
// measured is returned with `failure` set (not as an error), so the calibration can reject it.
Expected<CachedDetections> measure_pose(const Session& session, const PoseRecord& pose,
                                        const PoseMeasurementSettings& settings);

}  // namespace lscal::cli
