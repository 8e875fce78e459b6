#include "lscal/calib/session/rig_file.h"

#include <cmath>

#include <yaml-cpp/yaml.h>

#include "core/yaml_fields.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/estimate/rig_parameters.h"
#include "session/covariance_yaml.h"

namespace lscal {

namespace {

constexpr const char* kDistortionKeys[8] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};

Eigen::Vector3d read_vec3(detail::YamlReader& r, const YAML::Node& parent, const std::string& field,
                          const std::string& key) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  const YAML::Node n = parent && parent.IsMap() ? parent[key] : YAML::Node();
  if (!n || !n.IsSequence() || n.size() != 3) {
    r.fail(field, "must be a list of 3 numbers");
    return v;
  }
  for (int i = 0; i < 3; ++i) v[i] = r.as_double(n[static_cast<size_t>(i)], field + "[" + std::to_string(i) + "]");
  return v;
}

void emit_vec3(YAML::Emitter& e, const char* key, const Eigen::Vector3d& v) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << v[0] << v[1] << v[2] << YAML::EndSeq;
}

}  // namespace

Status RigFile::check() const {
  if (Status s = frame_camera.check(); !s) return s;
  if (line_sensor_pixels <= 0)
    return Error(ErrorCode::kInvalidArgument, "line_camera.sensor_pixels: must be a positive number of pixels");
  if (line_pixel_pitch_um < 0 || !std::isfinite(line_pixel_pitch_um))
    return Error(ErrorCode::kInvalidArgument, "line_camera.pixel_pitch_um: must be positive (micrometres)");
  if (nominal_f_px && !(*nominal_f_px > 0))
    return Error(ErrorCode::kInvalidArgument, "line_camera.nominal.f_px: must be positive (pixels)");
  if (calibration) {
    if (Status s = calibration->camera.intrinsics.check(); !s) return s.error().with_context("calibration");
    const ParameterCovariance& c = calibration->covariance;
    if (c.valid) {
      // Every name must be a parameter of the calibrated model: f, v0, its free coefficients, ...
      const LineDistortion model = calibration->camera.intrinsics.distortion;
      const auto free = free_coefficients(model);
      for (size_t i = 0; i < c.names.size(); ++i) {
        const std::string& name = c.names[i];
        const bool coefficient = rig_parameter_unit(name) == "1" && name.rfind("frame.", 0) != 0;
        bool known = !rig_parameter_unit(name).empty() && !coefficient;
        for (int k = 0; k < 4; ++k) known = known || (free[static_cast<size_t>(k)] && name == coefficient_name(model, k));
        if (!known)
          return Error(ErrorCode::kInvalidArgument, "calibration.covariance.parameters: '" + name +
                                                        "' is not a parameter of the distortion model " + std::string(to_string(model)));
        if (i < c.units.size() && c.units[i] != rig_parameter_unit(name))
          return Error(ErrorCode::kInvalidArgument, "calibration.covariance.units: " + name + " is in " + rig_parameter_unit(name) +
                                                        ", not '" + c.units[i] + "'");
      }
    }
    if (!(calibration->edge_variance_factor > 0) || !(calibration->marker_variance_factor > 0))
      return Error(ErrorCode::kInvalidArgument, "calibration.noise_variance_factors: must be positive");
    if (!(calibration->edge_redundancy >= 0) || !(calibration->marker_redundancy >= 0))
      return Error(ErrorCode::kInvalidArgument,
                   "calibration.noise_redundancy: must be zero (exact factor) or a positive number of degrees of freedom");
  }
  if (accuracy)
    if (Status s = accuracy->check(); !s) return s;
  if (motion) {
    ScanGeometry g;
    g.intrinsics.f = 1.0;  // only V is checked here
    g.velocity = motion->velocity_m_per_line;
    g.line_from_target = motion->line_from_target;
    if (Status s = g.check(); !s) return s.error().with_context("motion.velocity_m_per_line");
    if (motion->clock)
      if (Status s = motion->clock->check(); !s) return s.error().with_context("motion.clock");
    const Eigen::Index n = motion->covariance.rows();
    if (n > 0) {
      if (n < 9 || static_cast<size_t>(n) != motion->covariance_names.size())
        return Error(ErrorCode::kInvalidArgument, "motion.covariance: needs the 9 motion parameters V_x .. t3 first");
      static const char* kNames[9] = {"V_x", "V_y", "V_z", "r1", "r2", "r3", "t1", "t2", "t3"};
      static const char* kUnits[9] = {"m/line", "m/line", "m/line", "rad", "rad", "rad", "m", "m", "m"};
      for (int i = 0; i < 9; ++i) {
        if (motion->covariance_names[static_cast<size_t>(i)] != kNames[i])
          return Error(ErrorCode::kInvalidArgument, "motion.covariance.parameters[" + std::to_string(i) + "]: '" +
                                                        motion->covariance_names[static_cast<size_t>(i)] + "', expected " +
                                                        kNames[i] + " (order V_x V_y V_z r1 r2 r3 t1 t2 t3)");
        if (motion->covariance_units[static_cast<size_t>(i)] != kUnits[i])
          return Error(ErrorCode::kInvalidArgument, "motion.covariance.units: " + std::string(kNames[i]) + " is in " +
                                                        kUnits[i] + ", not " +
                                                        motion->covariance_units[static_cast<size_t>(i)]);
      }
    }
  }
  return Status::ok();
}

namespace {

Expected<RigFile> parse_rig_document(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Error(ErrorCode::kParse, source + ": not valid YAML: " + e.what());
  }
  if (!root || !root.IsMap()) return Error(ErrorCode::kParse, source + ": expected a YAML mapping at the top level");
  detail::YamlReader r(source);
  const std::string format = r.required_string(root, "format", "format");
  if (!r.failed() && format != kRigFormatName)
    r.fail("format", "must be '" + std::string(kRigFormatName) + "' (got '" + format + "'): not an lscal rig file");
  const int version = r.required_int(root, "format_version", "format_version");
  if (!r.failed() && version != kRigFormatVersion)
    r.fail("format_version", std::to_string(version) + " is not supported (this lscal reads version " +
                                 std::to_string(kRigFormatVersion) + ")");
  RigFile rig;
  rig.rig_id = r.optional_string(root, "rig_id").value_or("");

  const YAML::Node fc = r.required_map(root, "frame_camera");
  if (fc) {
    rig.frame_camera_id = r.optional_string(fc, "id").value_or("");
    const std::string model = r.required_string(fc, "frame_camera.model", "model");
    if (!r.failed() && model != "opencv")
      r.fail("frame_camera.model", "only 'opencv' (pinhole + OpenCV distortion) is supported (got '" + model + "')");
    FrameCamera& c = rig.frame_camera;
    c.width = r.required_int(fc, "frame_camera.image_width_px", "image_width_px");
    c.height = r.required_int(fc, "frame_camera.image_height_px", "image_height_px");
    c.params[FrameCamera::kFx] = r.required_double(fc, "frame_camera.fx_px", "fx_px");
    c.params[FrameCamera::kFy] = r.required_double(fc, "frame_camera.fy_px", "fy_px");
    c.params[FrameCamera::kCx] = r.required_double(fc, "frame_camera.cx_px", "cx_px");
    c.params[FrameCamera::kCy] = r.required_double(fc, "frame_camera.cy_px", "cy_px");
    if (const YAML::Node d = fc["distortion"]) {
      if (!d.IsMap()) {
        r.fail("frame_camera.distortion", "must be a mapping {k1, k2, p1, p2, k3[, k4, k5, k6]}");
      } else {
        for (const auto& kv : d) {
          if (!kv.first.IsScalar()) {
            r.fail("frame_camera.distortion", "keys must be coefficient names (k1 k2 p1 p2 k3 k4 k5 k6)");
            break;
          }
          const std::string key = kv.first.Scalar();
          bool known = false;
          for (int i = 0; i < 8; ++i) {
            if (key != kDistortionKeys[i]) continue;
            known = true;
            c.params[static_cast<size_t>(FrameCamera::kK1 + i)] = r.as_double(kv.second, "frame_camera.distortion." + key);
          }
          if (!known) r.fail("frame_camera.distortion." + key, "unknown coefficient (OpenCV names: k1 k2 p1 p2 k3 k4 k5 k6)");
        }
      }
    }
  }
  const YAML::Node lc = r.required_map(root, "line_camera");
  if (lc) {
    rig.line_camera_id = r.optional_string(lc, "id").value_or("");
    rig.line_sensor_pixels = r.required_int(lc, "line_camera.sensor_pixels", "sensor_pixels");
    rig.line_pixel_pitch_um = r.optional_double(lc, "line_camera.pixel_pitch_um", "pixel_pitch_um").value_or(0.0);
    if (auto end = r.optional_string(lc, "l1_end")) {
      if (*end == "high_v") {
        rig.l1_at_high_v = true;
      } else if (*end != "low_v") {
        r.fail("line_camera.l1_end", "'" + *end + "' is not low_v or high_v (the sensor end that sees feature line L1)");
      }
    }
    if (const YAML::Node nom = lc["nominal"]; nom && !nom.IsMap()) {
      r.fail("line_camera.nominal", "must be a mapping {f_px, v0_px}");
    } else if (nom) {
      rig.nominal_f_px = r.optional_double(nom, "line_camera.nominal.f_px", "f_px");
      rig.nominal_v0_px = r.optional_double(nom, "line_camera.nominal.v0_px", "v0_px");
    }
  }
  if (const YAML::Node cal = root["calibration"]) {
    if (!cal.IsMap()) {
      r.fail("calibration", "must be a mapping");
    } else {
      RigCalibration rc;
      LineScanIntrinsics& in = rc.camera.intrinsics;
      in.f = r.required_double(cal, "calibration.f_px", "f_px");
      in.v0 = r.required_double(cal, "calibration.v0_px", "v0_px");
      in.sensor_pixels = rig.line_sensor_pixels;
      const std::string model = r.required_string(cal, "calibration.distortion_model", "distortion_model");
      if (!r.failed()) {
        auto m = parse_line_distortion(model);
        if (!m) r.fail("calibration.distortion_model", m.error().message);
        else in.distortion = *m;
      }
      const YAML::Node k = cal["k"];
      if (!k || !k.IsSequence() || k.size() != 4) {
        r.fail("calibration.k", "must be a list of 4 numbers [k0, k1, k2, k3]");
      } else {
        for (size_t i = 0; i < 4; ++i) in.k[i] = r.as_double(k[i], "calibration.k[" + std::to_string(i) + "]");
      }
      const YAML::Node lff = r.required_map(cal, "line_from_frame");
      if (lff) {
        const Eigen::Vector3d rv = read_vec3(r, lff, "calibration.line_from_frame.rotation_vector_rad", "rotation_vector_rad");
        const Eigen::Vector3d t = read_vec3(r, lff, "calibration.line_from_frame.translation_m", "translation_m");
        rc.camera.line_from_frame = Rigid3d::from_rotation_vector(rv, t);
      }
      rc.f_stddev_px = r.optional_double(cal, "calibration.f_stddev_px", "f_stddev_px").value_or(0.0);
      rc.v0_stddev_px = r.optional_double(cal, "calibration.v0_stddev_px", "v0_stddev_px").value_or(0.0);
      rc.session = r.optional_string(cal, "session").value_or("");
      rc.calibrated_utc = r.optional_string(cal, "calibrated_utc").value_or("");
      if (const YAML::Node cov = cal["covariance"]; cov && !r.failed()) {
        detail::NamedCovariance nc = detail::read_named_covariance(r, cov, "calibration.covariance");
        if (!r.failed()) {
          rc.covariance.names = nc.names;
          rc.covariance.units = nc.units;
          rc.covariance.covariance = nc.matrix;
          rc.covariance.values.resize(static_cast<Eigen::Index>(nc.names.size()));
          FrameCamera frame = rig.frame_camera;
          for (size_t i = 0; i < nc.names.size() && !r.failed(); ++i) {
            auto v = rig_parameter(nc.names[i], rc.camera, frame);
            if (!v) r.fail("calibration.covariance.parameters[" + std::to_string(i) + "]", v.error().message);
            else rc.covariance.values[static_cast<Eigen::Index>(i)] = *v;
          }
          rc.covariance.valid = !r.failed();
        }
      }
      if (const YAML::Node nf = cal["noise_variance_factors"]) {
        if (!nf.IsMap()) {
          r.fail("calibration.noise_variance_factors", "must be a mapping {edges, markers}");
        } else {
          rc.edge_variance_factor = r.optional_double(nf, "calibration.noise_variance_factors.edges", "edges").value_or(1.0);
          rc.marker_variance_factor = r.optional_double(nf, "calibration.noise_variance_factors.markers", "markers").value_or(1.0);
        }
      }
      if (const YAML::Node nr = cal["noise_redundancy"]) {
        if (!nr.IsMap()) {
          r.fail("calibration.noise_redundancy", "must be a mapping {edges, markers} of degrees of freedom (0: exact factor)");
        } else {
          rc.edge_redundancy = r.optional_double(nr, "calibration.noise_redundancy.edges", "edges").value_or(0.0);
          rc.marker_redundancy = r.optional_double(nr, "calibration.noise_redundancy.markers", "markers").value_or(0.0);
        }
      }
      rig.calibration = rc;
    }
  }
  if (const YAML::Node acc = root["accuracy"]) {
    if (!acc.IsMap()) {
      r.fail("accuracy", "must be a mapping {position_mm, working_distance_m}");
    } else {
      AccuracyTarget a;
      a.position_mm = r.required_double(acc, "accuracy.position_mm", "position_mm");
      a.working_distance_m = r.required_double(acc, "accuracy.working_distance_m", "working_distance_m");
      rig.accuracy = a;
    }
  }
  if (const YAML::Node mo = root["motion"]) {
    if (!mo.IsMap()) {
      r.fail("motion", "must be a mapping {estimator, velocity_m_per_line, line_from_target, ..}");
    } else {
      RigMotion m;
      m.estimator = r.optional_string(mo, "estimator").value_or("");
      m.velocity_m_per_line = read_vec3(r, mo, "motion.velocity_m_per_line", "velocity_m_per_line");
      const YAML::Node lft = mo["line_from_target"];
      if (!lft || !lft.IsMap()) {
        r.fail("motion.line_from_target", lft ? "must be a mapping {rotation_vector_rad, translation_m}" : "missing");
      } else {
        const Eigen::Vector3d rv = read_vec3(r, lft, "motion.line_from_target.rotation_vector_rad", "rotation_vector_rad");
        const Eigen::Vector3d t = read_vec3(r, lft, "motion.line_from_target.translation_m", "translation_m");
        m.line_from_target = Rigid3d::from_rotation_vector(rv, t);
      }
      if (const YAML::Node ck = mo["clock"]) {
        if (!ck.IsMap()) {
          r.fail("motion.clock", "must be a mapping {kind: time, line_rate_hz} or {kind: encoder, metres_per_tick, encoder_divider}");
        } else {
          LineClock c;
          const std::string kind = r.required_string(ck, "motion.clock.kind", "kind");
          if (kind == "time") {
            c.kind = LineClock::Kind::kTime;
            c.line_rate_hz = r.required_double(ck, "motion.clock.line_rate_hz", "line_rate_hz");
          } else if (kind == "encoder") {
            c.kind = LineClock::Kind::kEncoder;
            c.metres_per_tick = r.required_double(ck, "motion.clock.metres_per_tick", "metres_per_tick");
            c.encoder_divider = r.required_int(ck, "motion.clock.encoder_divider", "encoder_divider");
          } else if (!r.failed()) {
            r.fail("motion.clock.kind", "'" + kind + "' is not time or encoder");
          }
          m.clock = c;
        }
      }
      m.session = r.optional_string(mo, "session").value_or("");
      m.calibrated_utc = r.optional_string(mo, "calibrated_utc").value_or("");
      if (const YAML::Node cov = mo["covariance"]; cov && !r.failed()) {
        detail::NamedCovariance nc = detail::read_named_covariance(r, cov, "motion.covariance");
        if (!r.failed()) {
          m.covariance_names = nc.names;
          m.covariance_units = nc.units;
          m.covariance = nc.matrix;
        }
      }
      rig.motion = m;
    }
  }
  if (r.failed()) return r.error();
  if (Status s = rig.check(); !s) return s.error().with_context(source);
  return rig;
}

}  // namespace

Expected<CalibrationState> static_calibration(const RigFile& rig) {
  if (!rig.calibration)
    return Error(ErrorCode::kInvalidArgument,
                 "rig '" + rig.rig_id + "' has no calibration section: run lscal calibrate first");
  CalibrationState s;
  s.camera = rig.calibration->camera;
  s.camera.intrinsics.sensor_pixels = rig.line_sensor_pixels;
  s.frame_camera = rig.frame_camera;
  return s;
}

RigMotion rig_motion(const MotionCalibration& calibration) {
  RigMotion m;
  m.estimator = calibration.estimator;
  m.velocity_m_per_line = calibration.geometry.velocity;
  m.line_from_target = calibration.geometry.line_from_target;
  if (calibration.covariance.rows() > 0 &&
      static_cast<size_t>(calibration.covariance.rows()) == calibration.parameter_names.size()) {
    m.covariance_names = calibration.parameter_names;
    m.covariance_units = calibration.parameter_units;
    m.covariance = calibration.covariance;
  }
  return m;
}

MotionCalibration motion_calibration(const RigMotion& motion, const LineScanIntrinsics& intrinsics) {
  MotionCalibration c;
  c.estimator = motion.estimator;
  c.success = true;
  c.geometry.intrinsics = intrinsics;
  c.geometry.velocity = motion.velocity_m_per_line;
  c.geometry.line_from_target = motion.line_from_target;
  // motion_parameters() without the motion layer's sources (the fuzz targets link this file alone).
  c.parameters.resize(9);
  c.parameters << motion.velocity_m_per_line, motion.line_from_target.rotation_vector(), motion.line_from_target.translation;
  if (motion.covariance.rows() >= 9) {
    // The motion parameters' block; refined intrinsics, if any, are the rig calibration's business.
    c.covariance = motion.covariance.topLeftCorner(9, 9);
    c.parameter_names.assign(motion.covariance_names.begin(), motion.covariance_names.begin() + 9);
    c.parameter_units.assign(motion.covariance_units.begin(), motion.covariance_units.begin() + 9);
  }
  return c;
}

Expected<RigFile> parse_rig_yaml(const std::string& text, const std::string& source) {
  // As parse_pattern_yaml: a yaml-cpp exception is bad input, and a finding for the fuzz target.
  try {
    return parse_rig_document(text, source);
  } catch (const YAML::Exception& e) {
    return Error(ErrorCode::kParse, source + ": " + detail::kUnexpectedYamlStructure + ": " + e.what());
  }
}

Expected<RigFile> load_rig_file(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  return parse_rig_yaml(*text, path);
}

std::string rig_to_yaml(const RigFile& rig) {
  YAML::Emitter e;
  e.SetDoublePrecision(12);
  e << YAML::Comment("lscal rig file: units are in the key names (_px pixels, _m metres, _rad radians, _um micrometres)");
  e << YAML::BeginMap;
  e << YAML::Key << "format" << YAML::Value << kRigFormatName;
  e << YAML::Key << "format_version" << YAML::Value << kRigFormatVersion;
  e << YAML::Key << "rig_id" << YAML::Value << YAML::DoubleQuoted << rig.rig_id;
  const FrameCamera& c = rig.frame_camera;
  e << YAML::Key << "frame_camera" << YAML::Value << YAML::BeginMap;
  if (!rig.frame_camera_id.empty()) e << YAML::Key << "id" << YAML::Value << YAML::DoubleQuoted << rig.frame_camera_id;
  e << YAML::Key << "model" << YAML::Value << "opencv" << YAML::Comment("pinhole + OpenCV distortion");
  e << YAML::Key << "image_width_px" << YAML::Value << c.width;
  e << YAML::Key << "image_height_px" << YAML::Value << c.height;
  e << YAML::Key << "fx_px" << YAML::Value << c.fx();
  e << YAML::Key << "fy_px" << YAML::Value << c.fy();
  e << YAML::Key << "cx_px" << YAML::Value << c.cx();
  e << YAML::Key << "cy_px" << YAML::Value << c.cy();
  e << YAML::Key << "distortion" << YAML::Value << YAML::BeginMap;
  const bool rational = c.params[FrameCamera::kK4] != 0 || c.params[FrameCamera::kK5] != 0 || c.params[FrameCamera::kK6] != 0;
  for (int i = 0; i < (rational ? 8 : 5); ++i)
    e << YAML::Key << kDistortionKeys[i] << YAML::Value << c.params[static_cast<size_t>(FrameCamera::kK1 + i)];
  e << YAML::EndMap << YAML::EndMap;
  e << YAML::Key << "line_camera" << YAML::Value << YAML::BeginMap;
  if (!rig.line_camera_id.empty()) e << YAML::Key << "id" << YAML::Value << YAML::DoubleQuoted << rig.line_camera_id;
  e << YAML::Key << "sensor_pixels" << YAML::Value << rig.line_sensor_pixels;
  if (rig.line_pixel_pitch_um > 0) e << YAML::Key << "pixel_pitch_um" << YAML::Value << rig.line_pixel_pitch_um;
  if (rig.l1_at_high_v) e << YAML::Key << "l1_end" << YAML::Value << "high_v";
  if (rig.nominal_f_px || rig.nominal_v0_px) {
    e << YAML::Key << "nominal" << YAML::Value << YAML::BeginMap;
    if (rig.nominal_f_px) e << YAML::Key << "f_px" << YAML::Value << *rig.nominal_f_px;
    if (rig.nominal_v0_px) e << YAML::Key << "v0_px" << YAML::Value << *rig.nominal_v0_px;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  if (rig.calibration) {
    const RigCalibration& rc = *rig.calibration;
    const LineScanIntrinsics& in = rc.camera.intrinsics;
    e << YAML::Key << "calibration" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "f_px" << YAML::Value << in.f;
    e << YAML::Key << "v0_px" << YAML::Value << in.v0;
    e << YAML::Key << "distortion_model" << YAML::Value << std::string(to_string(in.distortion))
      << YAML::Comment("v = f d(s) + v0, d(s) = s + k0 s^2 + k1 s^3 + k2 s^5 + k3 s^7");
    e << YAML::Key << "k" << YAML::Value << YAML::Flow << YAML::BeginSeq << in.k[0] << in.k[1] << in.k[2] << in.k[3]
      << YAML::EndSeq;
    e << YAML::Key << "line_from_frame" << YAML::Value << YAML::BeginMap;
    emit_vec3(e, "rotation_vector_rad", rc.camera.line_from_frame.rotation_vector());
    emit_vec3(e, "translation_m", rc.camera.line_from_frame.translation);
    e << YAML::EndMap;
    e << YAML::Key << "f_stddev_px" << YAML::Value << rc.f_stddev_px;
    e << YAML::Key << "v0_stddev_px" << YAML::Value << rc.v0_stddev_px;
    if (!rc.session.empty()) e << YAML::Key << "session" << YAML::Value << YAML::DoubleQuoted << rc.session;
    if (!rc.calibrated_utc.empty()) e << YAML::Key << "calibrated_utc" << YAML::Value << YAML::DoubleQuoted << rc.calibrated_utc;
    if (rc.covariance.valid) {
      e << YAML::Key << "covariance" << YAML::Comment("joint covariance of the calibrated parameters; matrix is a cv::Mat for cv::FileStorage")
        << YAML::Value;
      detail::emit_named_covariance(e, {rc.covariance.names, rc.covariance.units, rc.covariance.covariance});
    }
    e << YAML::Key << "noise_variance_factors" << YAML::Comment("estimated / stated noise variance of the calibration's detections")
      << YAML::Value << YAML::BeginMap << YAML::Key << "edges" << YAML::Value << rc.edge_variance_factor << YAML::Key
      << "markers" << YAML::Value << rc.marker_variance_factor << YAML::EndMap;
    e << YAML::Key << "noise_redundancy" << YAML::Comment("degrees of freedom of each factor (0: exact); verify's F-tests use them")
      << YAML::Value << YAML::BeginMap << YAML::Key << "edges" << YAML::Value << rc.edge_redundancy << YAML::Key << "markers"
      << YAML::Value << rc.marker_redundancy << YAML::EndMap;
    e << YAML::EndMap;
  }
  if (rig.accuracy) {
    e << YAML::Key << "accuracy" << YAML::Comment("what the user needs: the 1-sigma position error on the view plane at the working distance")
      << YAML::Value << YAML::BeginMap << YAML::Key << "position_mm" << YAML::Value << rig.accuracy->position_mm << YAML::Key
      << "working_distance_m" << YAML::Value << rig.accuracy->working_distance_m << YAML::EndMap;
  }
  if (rig.motion) {
    const RigMotion& m = *rig.motion;
    e << YAML::Key << "motion" << YAML::Comment("the target's motion relative to the rig: constant velocity, no rotation")
      << YAML::Value << YAML::BeginMap;
    if (!m.estimator.empty()) e << YAML::Key << "estimator" << YAML::Value << m.estimator;
    emit_vec3(e, "velocity_m_per_line", m.velocity_m_per_line);
    e << YAML::Key << "line_from_target" << YAML::Comment("the target's pose at line 0") << YAML::Value << YAML::BeginMap;
    emit_vec3(e, "rotation_vector_rad", m.line_from_target.rotation_vector());
    emit_vec3(e, "translation_m", m.line_from_target.translation);
    e << YAML::EndMap;
    if (m.clock) {
      e << YAML::Key << "clock" << YAML::Value << YAML::BeginMap;
      if (m.clock->kind == LineClock::Kind::kTime) {
        e << YAML::Key << "kind" << YAML::Value << "time" << YAML::Key << "line_rate_hz" << YAML::Value << m.clock->line_rate_hz;
      } else {
        e << YAML::Key << "kind" << YAML::Value << "encoder" << YAML::Key << "metres_per_tick" << YAML::Value
          << m.clock->metres_per_tick << YAML::Key << "encoder_divider" << YAML::Value << m.clock->encoder_divider;
      }
      e << YAML::EndMap;
    }
    if (!m.session.empty()) e << YAML::Key << "session" << YAML::Value << YAML::DoubleQuoted << m.session;
    if (!m.calibrated_utc.empty()) e << YAML::Key << "calibrated_utc" << YAML::Value << YAML::DoubleQuoted << m.calibrated_utc;
    if (m.covariance.rows() > 0) {
      e << YAML::Key << "covariance" << YAML::Comment("of V, the pose at line 0 (and refined intrinsics); matrix is a cv::Mat")
        << YAML::Value;
      detail::emit_named_covariance(e, {m.covariance_names, m.covariance_units, m.covariance});
    }
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  // The directive makes the file a cv::FileStorage file as well (OpenCV wants "%YAML" first).
  return "%YAML 1.2\n---\n" + std::string(e.c_str()) + "\n";
}

}  // namespace lscal
