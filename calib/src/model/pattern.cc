#include "lscal/calib/model/pattern.h"

#include <cmath>
#include <set>
#include <sstream>

#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

#include "core/yaml_fields.h"
#include "lscal/calib/core/singular_vectors.h"
#include "lscal/calib/core/file_io.h"

namespace lscal {

namespace {

std::vector<PatternMarker> six_markers(double w, double total_h, double margin_x, double margin_y) {
  std::vector<PatternMarker> m;
  const double xs[2] = {-margin_x, w + margin_x};
  const double ys[3] = {-margin_y, 0.5 * total_h, total_h + margin_y};
  int id = 0;
  for (double y : ys)
    for (double x : xs) m.push_back({id++, Eigen::Vector2d(x, y)});
  return m;
}

}  // namespace

Pattern Pattern::paper_simulation() {
  Pattern p;
  p.name = "li2016-simulation";
  p.triangle_width = 0.24;
  p.triangle_height = 0.06;
  p.num_triangles = 3;
  p.marker_size = 0.02;
  p.markers = six_markers(p.triangle_width, p.height(), 0.03, 0.03);
  p.sheet_width = 0.420;  // A3 landscape: the 0.36 m x 0.24 m layout does not fit A4
  p.sheet_height = 0.297;
  p.sheet_origin = Eigen::Vector2d(0.09, 0.0585);  // markers (squares to 0.05 m beyond the triangles) on the sheet
  return p;
}

Pattern Pattern::paper_real() {
  Pattern p;
  p.name = "li2016-real";
  p.triangle_width = 0.24;
  p.triangle_height = 0.04;
  p.num_triangles = 3;
  p.marker_size = 0.008;
  p.markers = six_markers(p.triangle_width, p.height(), 0.012, 0.012);
  p.sheet_width = 0.297;
  p.sheet_height = 0.210;
  p.sheet_origin = Eigen::Vector2d(0.0285, 0.055);
  return p;
}

Status Pattern::check() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status(Error(ErrorCode::kInvalidArgument, field + ": " + why));
  };
  if (!std::isfinite(triangle_width) || triangle_width <= 0)
    return bad("triangles.width", "must be a positive length in metres");
  if (!std::isfinite(triangle_height) || triangle_height <= 0)
    return bad("triangles.height", "must be a positive length in metres");
  if (num_triangles < 2)
    return bad("triangles.count", "must be at least 2 (got " + std::to_string(num_triangles) + ")");
  if (num_triangles > 64) return bad("triangles.count", "more than 64 triangles is not supported");
  if (!std::isfinite(marker_size) || marker_size <= 0)
    return bad("markers.size", "must be a positive length in metres");
  if (markers.size() < 4)
    return bad("markers.centres", "at least 4 markers are needed for the pattern pose (got " +
                                      std::to_string(markers.size()) + ")");
  std::set<int> ids;
  for (const auto& m : markers) {
    if (!ids.insert(m.id).second) return bad("markers.centres", "duplicate marker id " + std::to_string(m.id));
    if (!m.centre.allFinite()) return bad("markers.centres", "marker " + std::to_string(m.id) + " is not finite");
  }
  if (!std::isfinite(sheet_width) || !std::isfinite(sheet_height) || sheet_width <= 0 || sheet_height <= 0)
    return bad("sheet", "width and height must be positive lengths in metres");
  return Status::ok();
}

Eigen::Vector3d Pattern::feature_line(int i) const {
  assert(i >= 1 && i <= num_lines());
  const int k = (i - 1) / 2;
  Eigen::Vector3d l;
  if (i % 2 == 1) {
    l = Eigen::Vector3d(0.0, 1.0, -k * triangle_height);
  } else {
    l = Eigen::Vector3d(triangle_height / triangle_width, 1.0, -(k + 1) * triangle_height);
  }
  return l / l.head<2>().norm();
}

const PatternMarker* Pattern::find_marker(int id) const {
  for (const auto& m : markers)
    if (m.id == id) return &m;
  return nullptr;
}

Expected<PatternCut> cut_pattern(const Pattern& pattern, const Eigen::Vector3d& line) {
  const double norm = line.head<2>().norm();
  if (!line.allFinite() || norm < 1e-12)
    return Error(ErrorCode::kDegenerate, "the cut line is undefined (the pattern is parallel to the view plane)");
  PatternCut cut;
  cut.line = line / norm;
  const double w = pattern.triangle_width;
  for (int i = 1; i <= pattern.num_lines(); ++i) {
    const Eigen::Vector3d p = cut.line.cross(pattern.feature_line(i));
    if (std::abs(p.z()) < 1e-12)
      return Error(ErrorCode::kDegenerate,
                   "the cut is parallel to feature line L" + std::to_string(i));
    const Eigen::Vector2d x = p.head<2>() / p.z();
    if (!(x.x() > 0.0 && x.x() < w))
      return Error(ErrorCode::kDegenerate,
                   "the cut misses feature line L" + std::to_string(i) + " (crosses it at X = " +
                       std::to_string(x.x()) + " m, outside the triangle edge 0 < X < w)");
    cut.points.push_back(x);
  }
  return cut;
}

Expected<PatternCut> cut_pattern_with_plane(const Pattern& pattern, const Eigen::Vector4d& plane) {
  return cut_pattern(pattern, Eigen::Vector3d(plane[0], plane[1], plane[3]));
}

namespace {

Expected<PatternCut> cut_from_edges_paper(const Pattern& pattern, const std::vector<double>& v) {
  if (pattern.num_triangles != 3)
    return Error(ErrorCode::kInvalidArgument,
                 "the paper's cross-ratio formulas need n = 3 triangles; use the least-squares method");
  const double w = pattern.triangle_width;
  const double h = pattern.triangle_height;
  const double v2 = v[1], v3 = v[2], v4 = v[3], v5 = v[4], v6 = v[5];
  const double X3 = w / (1.0 - (v2 - v6) * (v4 - v3) / (2.0 * (v4 - v6) * (v2 - v3)));
  const double X5 = w / (1.0 - 2.0 * (v4 - v2) * (v6 - v5) / ((v6 - v2) * (v4 - v5)));
  const double Y3 = h, Y5 = 2.0 * h;
  const Eigen::Vector3d line(Y3 - Y5, X5 - X3, X3 * Y5 - X5 * Y3);
  return cut_pattern(pattern, line);
}

Expected<PatternCut> cut_from_edges_least_squares(const Pattern& pattern, const std::vector<double>& v) {
  const int n = pattern.num_triangles;
  if (n < 3)
    return Error(ErrorCode::kDegenerate,
                 "the cross-ratio correspondence needs n >= 3 triangles (the pattern has " +
                     std::to_string(n) + "): with n = 2 initialise from a nominal line_from_frame");
  // Hypotenuse edges P_2, P_4, ... are equally spaced along the cut (parallel, equally spaced
  // lines): affine position lambda = k. Fit the 1-D homography v -> lambda on normalised v.
  double mean = 0.0;
  for (int k = 0; k < n; ++k) mean += v[2 * k + 1];
  mean /= n;
  double scale = 0.0;
  for (int k = 0; k < n; ++k) scale += std::abs(v[2 * k + 1] - mean);
  scale = scale > 0 ? scale / n : 1.0;
  Eigen::MatrixXd A(n, 4);
  for (int k = 0; k < n; ++k) {
    const double u = (v[2 * k + 1] - mean) / scale;
    A.row(k) << u, 1.0, -k * u, -static_cast<double>(k);
  }
  const Eigen::Vector4d H = null_vector(A);
  auto lambda = [&](double vi) {
    const double u = (vi - mean) / scale;
    return (H[0] * u + H[1]) / (H[2] * u + H[3]);
  };
  // On base L_{2k+1} (Y = kh) the hypotenuse coordinate c = Y + (h/w) X equals (lambda + 1) h,
  // so X = w (lambda + 1 - k). Fit X = alpha Y + beta through the n base points.
  const double w = pattern.triangle_width;
  const double h = pattern.triangle_height;
  Eigen::MatrixXd B(n, 2);
  Eigen::VectorXd x(n);
  for (int k = 0; k < n; ++k) {
    B.row(k) << k * h, 1.0;
    x[k] = w * (lambda(v[2 * k]) + 1.0 - k);
  }
  const Eigen::Vector2d ab = B.colPivHouseholderQr().solve(x);
  return cut_pattern(pattern, Eigen::Vector3d(1.0, -ab[0], -ab[1]));
}

}  // namespace

Expected<PatternCut> cut_from_edges(const Pattern& pattern, const std::vector<double>& v,
                                    CrossRatioMethod method) {
  if (static_cast<int>(v.size()) != pattern.num_lines())
    return Error(ErrorCode::kInvalidArgument,
                 "the cross-ratio correspondence needs all " + std::to_string(pattern.num_lines()) +
                     " edges, got " + std::to_string(v.size()));
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]))
      return Error(ErrorCode::kInvalidArgument, "edge v" + std::to_string(i + 1) + " is not finite");
    if (i > 0 && v[i] == v[i - 1])
      return Error(ErrorCode::kDegenerate, "edges v" + std::to_string(i) + " and v" +
                                               std::to_string(i + 1) + " coincide");
  }
  return method == CrossRatioMethod::kPaper ? cut_from_edges_paper(pattern, v)
                                            : cut_from_edges_least_squares(pattern, v);
}

namespace {

Expected<Pattern> parse_pattern_document(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Error(ErrorCode::kParse, source + ": not valid YAML: " + e.what());
  }
  detail::YamlReader r(source);
  Pattern p;
  p.markers.clear();
  if (!root || !root.IsMap()) return Error(ErrorCode::kParse, source + ": expected a YAML mapping at the top level");
  if (auto s = r.optional_string(root, "name")) p.name = *s;
  if (auto units = r.optional_string(root, "units"); units && *units != "metre" && *units != "meter")
    r.fail("units", "only 'metre' is supported (got '" + *units + "')");
  const YAML::Node tri = r.required_map(root, "triangles");
  if (tri) {
    p.triangle_width = r.required_double(tri, "triangles.width", "width");
    p.triangle_height = r.required_double(tri, "triangles.height", "height");
    p.num_triangles = r.optional_int(tri, "triangles.count", "count").value_or(3);
  }
  const YAML::Node mk = r.required_map(root, "markers");
  if (mk) {
    p.marker_size = r.required_double(mk, "markers.size", "size");
    const YAML::Node centres = mk["centres"];
    if (!centres || !centres.IsSequence()) {
      r.fail("markers.centres", "missing: a list of {id, x, y}");
    } else {
      for (size_t i = 0; i < centres.size(); ++i) {
        const std::string field = "markers.centres[" + std::to_string(i) + "]";
        PatternMarker m;
        m.id = r.optional_int(centres[i], field + ".id", "id").value_or(static_cast<int>(i));
        m.centre.x() = r.required_double(centres[i], field + ".x", "x");
        m.centre.y() = r.required_double(centres[i], field + ".y", "y");
        p.markers.push_back(m);
      }
    }
  }
  if (const YAML::Node sheet = root["sheet"]; sheet && !sheet.IsMap()) {
    r.fail("sheet", "must be a mapping {width, height, origin: [x, y]}");
  } else if (sheet) {
    p.sheet_width = r.required_double(sheet, "sheet.width", "width");
    p.sheet_height = r.required_double(sheet, "sheet.height", "height");
    if (const YAML::Node o = sheet["origin"]) {
      if (!o.IsSequence() || o.size() != 2) {
        r.fail("sheet.origin", "must be [x, y] in metres");
      } else {
        p.sheet_origin = Eigen::Vector2d(r.as_double(o[0], "sheet.origin[0]"), r.as_double(o[1], "sheet.origin[1]"));
      }
    }
  }
  if (r.failed()) return r.error();
  if (Status st = p.check(); !st) return st.error().with_context(source);
  return p;
}

}  // namespace

Expected<Pattern> parse_pattern_yaml(const std::string& text, const std::string& source) {
  // yaml-cpp throws where the document's shape is not what the reader checked for; that is bad input
  // too. The fuzz target (tests/fuzz) treats reaching this as a finding: each such place gets its own
  // check and a message naming the key.
  try {
    return parse_pattern_document(text, source);
  } catch (const YAML::Exception& e) {
    return Error(ErrorCode::kParse, source + ": " + detail::kUnexpectedYamlStructure + ": " + e.what());
  }
}

Expected<Pattern> load_pattern(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  return parse_pattern_yaml(*text, path);
}

std::string pattern_to_yaml(const Pattern& p) {
  YAML::Emitter e;
  e.SetDoublePrecision(9);
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << p.name;
  e << YAML::Key << "units" << YAML::Value << "metre";
  e << YAML::Key << "triangles" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "width" << YAML::Value << p.triangle_width;
  e << YAML::Key << "height" << YAML::Value << p.triangle_height;
  e << YAML::Key << "count" << YAML::Value << p.num_triangles;
  e << YAML::EndMap;
  e << YAML::Key << "markers" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "size" << YAML::Value << p.marker_size;
  e << YAML::Key << "centres" << YAML::Value << YAML::BeginSeq;
  for (const auto& m : p.markers) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "id" << YAML::Value << m.id << YAML::Key << "x"
      << YAML::Value << m.centre.x() << YAML::Key << "y" << YAML::Value << m.centre.y() << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  e << YAML::Key << "sheet" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "width" << YAML::Value << p.sheet_width;
  e << YAML::Key << "height" << YAML::Value << p.sheet_height;
  e << YAML::Key << "origin" << YAML::Value << YAML::Flow << YAML::BeginSeq << p.sheet_origin.x()
    << p.sheet_origin.y() << YAML::EndSeq;
  e << YAML::EndMap << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace lscal
