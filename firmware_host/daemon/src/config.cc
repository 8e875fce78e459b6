#include "lscal/daemon/config.h"

#include <arpa/inet.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>

#include <yaml-cpp/yaml.h>

#include "lscal/calib/core/file_io.h"

namespace lscal::daemon {
namespace {

// Reads typed values out of one YAML map, naming "<file>: <path>.<key>" in every error.
class Block {
 public:
  Block(const YAML::Node& node, std::string source, std::string path)
      : node_(node), source_(std::move(source)), path_(std::move(path)) {}

  Error error(const std::string& key, const std::string& message) const {
    return {ErrorCode::kInvalidArgument, source_ + ": " + qualified(key) + ": " + message};
  }
  std::string qualified(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  bool has(const std::string& key) const { return node_[key].IsDefined() && !node_[key].IsNull(); }

  Status check_map() const {
    if (!node_.IsMap()) return Error(ErrorCode::kInvalidArgument, source_ + ": " + (path_.empty() ? "top level" : path_) + ": expected a map");
    return Status::ok();
  }
  Status check_known(const std::set<std::string>& known) const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!known.count(key)) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        return error(key, "unknown key (known: " + list + ")");
      }
    }
    return Status::ok();
  }

  template <typename T>
  Status read(const std::string& key, T& out, const char* type_name) const {
    if (!has(key)) return Status::ok();
    try {
      out = node_[key].as<T>();
    } catch (const YAML::Exception&) {
      return error(key, std::string("expected ") + type_name);
    }
    return Status::ok();
  }
  // A value outside `limits` (the options' own, where they have a check()): "<key>: must be in ...".
  template <typename T>
  Status in_limits(const std::string& key, T& out, const Limits& limits, const char* type_name) const {
    Status s = read(key, out, type_name);
    if (!s) return s;
    if (has(key) && !limits.allows(static_cast<double>(out))) return error(key, limits.refusal(node_[key].Scalar()));
    return Status::ok();
  }
  Status number(const std::string& key, double& out, const Limits& limits) const { return in_limits(key, out, limits, "a number"); }
  Status integer(const std::string& key, int& out, const Limits& limits) const { return in_limits(key, out, limits, "an integer"); }
  // The check() of the options this block filled: its refusals name this block too.
  Status checked(const Status& check) const {
    if (check) return check;
    return Error(ErrorCode::kInvalidArgument, source_ + ": " + (path_.empty() ? "" : path_ + ": ") + check.error().message);
  }
  Status boolean(const std::string& key, bool& out) const { return read(key, out, "true or false"); }
  Status path(const std::string& key, std::filesystem::path& out, const std::filesystem::path& base) const {
    std::string text;
    Status s = read(key, text, "a path");
    if (!s) return s;
    if (!has(key)) return Status::ok();
    if (text.empty()) return error(key, "must not be empty");
    // "$STATE_DIRECTORY/..." and "$RUNTIME_DIRECTORY/...": systemd sets both for the unit.
    if (text[0] == '$') {
      const size_t slash = text.find('/');
      const std::string var = text.substr(1, slash == std::string::npos ? std::string::npos : slash - 1);
      const char* value = std::getenv(var.c_str());
      if (!value || !*value)
        return error(key, "uses $" + var + ", which is not set (systemd sets it from the unit; else export it)");
      text = std::string(value) + (slash == std::string::npos ? "" : text.substr(slash));
    }
    std::filesystem::path p(text);
    out = p.is_absolute() ? p : base / p;
    return Status::ok();
  }
  Expected<Block> child(const std::string& key) const {
    Block b(node_[key], source_, qualified(key));
    if (!has(key)) return Block(YAML::Node(YAML::NodeType::Map), source_, qualified(key));
    Status s = b.check_map();
    if (!s) return s.error();
    return b;
  }
  const YAML::Node& node() const { return node_; }

 private:
  YAML::Node node_;
  std::string source_;
  std::string path_;
};

#define LSCAL_TRY(expr)              \
  do {                               \
    Status lscal_try_ = (expr);      \
    if (!lscal_try_) return lscal_try_.error(); \
  } while (false)

Status parse_control(const Block& b, ControlConfig& c, const std::filesystem::path& base) {
  LSCAL_TRY(b.check_known({"socket", "group", "mode", "max_request_bytes", "max_clients", "max_requests_per_s"}));
  LSCAL_TRY(b.path("socket", c.socket, base));
  LSCAL_TRY(b.read("group", c.group, "a group name"));
  if (b.has("mode")) {
    std::string text;
    LSCAL_TRY(b.read("mode", text, "an octal mode string such as \"0660\""));
    char* end = nullptr;
    const unsigned long mode = std::strtoul(text.c_str(), &end, 8);
    if (text.empty() || *end != '\0' || mode > 0777) return b.error("mode", "expected an octal mode such as \"0660\"");
    if (mode & 0007) return b.error("mode", "must not give access to others (use a group)");
    c.mode = static_cast<unsigned>(mode);
  }
  int max_bytes = static_cast<int>(c.max_request_bytes);
  LSCAL_TRY(b.integer("max_request_bytes", max_bytes, Limits::closed(256, 16 << 20)));
  c.max_request_bytes = static_cast<size_t>(max_bytes);
  LSCAL_TRY(b.integer("max_clients", c.max_clients, Limits::closed(1, 1024)));
  LSCAL_TRY(b.integer("max_requests_per_s", c.max_requests_per_s, Limits::closed(1, 100000)));
  return Status::ok();
}

#ifdef LSCAL_WITH_WEB
constexpr bool kWebConsoleBuilt = true;
#else
constexpr bool kWebConsoleBuilt = false;
#endif

// The page's files: installed with lscald, else (a build directory) the source tree's.
std::filesystem::path default_web_assets() {
#ifdef LSCAL_WEB_ASSETS
  std::error_code ec;
  if (std::filesystem::is_directory(LSCAL_WEB_ASSETS, ec)) return LSCAL_WEB_ASSETS;
#endif
#ifdef LSCAL_SOURCE_WEB_ASSETS
  return LSCAL_SOURCE_WEB_ASSETS;
#else
  return "/usr/share/lscal/web";
#endif
}

Status parse_web(const Block& b, WebConfig& w, const std::filesystem::path& base) {
  LSCAL_TRY(b.check_known({"enabled", "address", "port", "token_file", "assets", "hostnames", "max_request_bytes",
                           "max_requests_per_s", "max_clients", "session_hours"}));
  LSCAL_TRY(b.boolean("enabled", w.enabled));
  if (w.enabled && !kWebConsoleBuilt)
    return b.error("enabled", "this lscald was built without the web console (configure with -DLSCAL_WITH_WEB=ON)");
  LSCAL_TRY(b.read("address", w.address, "an IPv4 address"));
  in_addr parsed{};
  if (::inet_pton(AF_INET, w.address.c_str(), &parsed) != 1)
    return b.error("address", "'" + w.address + "' is not an IPv4 address (127.0.0.1: this machine only; 0.0.0.0: every interface)");
  LSCAL_TRY(b.integer("port", w.port, Limits::closed(0, 65535)));
  LSCAL_TRY(b.path("token_file", w.token_file, base));
  LSCAL_TRY(b.path("assets", w.assets, base));
  if (w.assets.empty()) w.assets = default_web_assets();
  LSCAL_TRY(b.read("hostnames", w.hostnames, "a list of host names"));
  for (const std::string& h : w.hostnames) {
    const bool ok = !h.empty() && h.size() <= 253 && std::all_of(h.begin(), h.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '.';
    });
    if (!ok) return b.error("hostnames", "'" + h + "' is not a host name ([A-Za-z0-9.-])");
  }
  int max_bytes = static_cast<int>(w.max_request_bytes);
  LSCAL_TRY(b.integer("max_request_bytes", max_bytes, Limits::closed(256, 1 << 20)));
  w.max_request_bytes = static_cast<size_t>(max_bytes);
  LSCAL_TRY(b.integer("max_requests_per_s", w.max_requests_per_s, Limits::closed(1, 10000)));
  LSCAL_TRY(b.integer("max_clients", w.max_clients, Limits::closed(1, 1024)));
  LSCAL_TRY(b.integer("session_hours", w.session_hours, Limits::closed(1, 24 * 30)));
  return Status::ok();
}

Status parse_capture(const Block& b, acquire::StereoCaptureOptions& o) {
  LSCAL_TRY(b.check_known({"frame_sync", "line_timeout_ms", "frame_timeout_ms", "max_free_running_skew_ms"}));
  if (b.has("frame_sync")) {
    std::string s;
    LSCAL_TRY(b.read("frame_sync", s, "a string"));
    if (s == "triggered") o.frame_sync = acquire::FrameSync::kTriggered;
    else if (s == "free_running") o.frame_sync = acquire::FrameSync::kFreeRunningNearest;
    else return b.error("frame_sync", "expected 'triggered' or 'free_running'");
  }
  int line_ms = static_cast<int>(o.line_timeout.count()), frame_ms = static_cast<int>(o.frame_timeout.count());
  int skew_ms = static_cast<int>(o.max_free_running_skew.count());
  using Stereo = acquire::StereoCaptureOptions;
  LSCAL_TRY(b.integer("line_timeout_ms", line_ms, Stereo::kTimeoutMsLimits));
  LSCAL_TRY(b.integer("frame_timeout_ms", frame_ms, Stereo::kTimeoutMsLimits));
  LSCAL_TRY(b.integer("max_free_running_skew_ms", skew_ms, Stereo::kSkewMsLimits));
  o.line_timeout = std::chrono::milliseconds(line_ms);
  o.frame_timeout = std::chrono::milliseconds(frame_ms);
  o.max_free_running_skew = std::chrono::milliseconds(skew_ms);
  return b.checked(o.check());
}

Status parse_simulation(const Block& b, SimulationConfig& sim) {
  LSCAL_TRY(b.check_known({"operator", "poses", "jitter", "seed", "blur_sigma_px", "read_noise_dn", "bit_depth", "truth", "conveyor"}));
  sim.enabled = true;
  if (b.has("operator")) {
    std::string mode;
    LSCAL_TRY(b.read("operator", mode, "a string"));
    if (mode != "guided" && mode != "list") return b.error("operator", "must be 'guided' (follow the guidance) or 'list' (simulation.poses in order)");
    sim.guided = mode == "guided";
  }
  if (b.has("jitter")) {
    auto jitter = b.child("jitter");
    if (!jitter) return jitter.error();
    LSCAL_TRY(jitter->check_known({"translation_mm", "rotation_deg"}));
    LSCAL_TRY(jitter->number("translation_mm", sim.jitter_translation_mm, Limits::closed(0, 50)));
    LSCAL_TRY(jitter->number("rotation_deg", sim.jitter_rotation_deg, Limits::closed(0, 10)));
  }
  if (b.has("poses")) {
    LSCAL_TRY(b.read("poses", sim.poses, "a list of paper pose numbers 1..10"));
    if (sim.poses.empty()) return b.error("poses", "must list at least one pose");
    for (int j : sim.poses)
      if (j < 1 || j > 10) return b.error("poses", "pose " + std::to_string(j) + " is not one of the paper's poses 1..10");
  }
  int seed = static_cast<int>(sim.render.seed);
  LSCAL_TRY(b.integer("seed", seed, Limits::closed(0, 1 << 30)));
  sim.render.seed = static_cast<uint64_t>(seed);
  LSCAL_TRY(b.number("blur_sigma_px", sim.render.blur_sigma_px, RenderOptions::kBlurSigmaPxLimits));
  LSCAL_TRY(b.number("read_noise_dn", sim.render.read_noise_dn, RenderOptions::kReadNoiseDnLimits));
  LSCAL_TRY(b.read("bit_depth", sim.render.bit_depth, "an integer"));
  LSCAL_TRY(b.checked(sim.render.check()));  // bit_depth: 8, 12 or 16
  if (b.has("conveyor")) {
    auto conveyor = b.child("conveyor");
    if (!conveyor) return conveyor.error();
    LSCAL_TRY(conveyor->check_known({"speed_mm_per_s", "direction", "speed_variation", "variation_period_s"}));
    LSCAL_TRY(conveyor->number("speed_mm_per_s", sim.conveyor_speed_mm_per_s, Limits::closed(1, 1e5)));
    // acquire::BeltMotion::check()'s ranges: the belt never stops.
    LSCAL_TRY(conveyor->number("speed_variation", sim.conveyor_speed_variation, Limits::closed(0, 0.9)));
    LSCAL_TRY(conveyor->number("variation_period_s", sim.conveyor_variation_period_s, Limits::closed(1e-3, 1e4)));
    std::vector<double> d;
    LSCAL_TRY(conveyor->read("direction", d, "a list of 3 numbers (x, y, z in the line camera's frame)"));
    if (conveyor->has("direction")) {
      const double n = d.size() == 3 ? std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) : 0.0;
      if (d.size() != 3 || !(n > 0) || !(std::abs(d[0]) > 0.1 * n))
        return conveyor->error("direction", "must be 3 numbers (x, y, z in the line camera's frame) with x not near 0 (x crosses the view plane)");
      sim.conveyor_direction = {d[0] / n, d[1] / n, d[2] / n};
    }
  }
  auto truth = b.child("truth");
  if (!truth) return truth.error();
  LSCAL_TRY(truth->check_known({"f_px", "v0_px", "k1"}));
  LSCAL_TRY(truth->number("f_px", sim.line_f_px, Limits::closed(100, 1e6)));
  LSCAL_TRY(truth->number("v0_px", sim.line_v0_px, Limits::closed(0, 1e5)));
  LSCAL_TRY(truth->number("k1", sim.line_k1, Limits::closed(-1, 1)));
  return Status::ok();
}

// The limits of one of the line camera's numeric settings (LineScanConfig::numeric_settings()).
Limits line_camera_limits(const std::string& key) {
  for (const auto& setting : acquire::LineScanConfig::numeric_settings())
    if (key == setting.key) return setting.limits;
  return Limits::closed(-1e300, 1e300);
}

// The scan's encoder: read here, checked by the line camera's own rules (LineScanConfig::check()
// and scan_line_clock()) on the camera configuration a scan would apply; their refusals are put
// in the words of this block (scan.encoder.<field>) with what to do.
Status parse_scan_encoder(const Block& scan_block, const Block& b, ScanConfig& scan) {
  LSCAL_TRY(b.check_known({"trigger", "divider", "um_per_tick"}));
  if (b.has("trigger")) {
    std::string text;
    LSCAL_TRY(b.read("trigger", text, "a camera input line such as Line1"));
    auto t = acquire::parse_trigger_source(text);
    if (!t) return b.error("trigger", t.error().message + "; name the camera input the encoder is wired to");
    scan.encoder.trigger = *t;
  }
  LSCAL_TRY(b.integer("divider", scan.encoder.divider, line_camera_limits("encoder_divider")));
  LSCAL_TRY(b.number("um_per_tick", scan.encoder.um_per_tick, line_camera_limits("encoder_um_per_tick")));
  const acquire::LineScanConfig camera = scan.line_camera(acquire::LineScanConfig{});
  Status checked = camera.check();
  if (checked) {
    auto clock = camera.scan_line_clock();
    if (!clock) checked = clock.error();
  }
  if (checked) return Status::ok();
  // "setting 'encoder_um_per_tick': why" -> "scan.encoder.um_per_tick: why (what to do)".
  struct Field {
    const char* setting;
    const char* key;
    const char* fix;
  };
  static constexpr Field kFields[] = {
      {"'trigger_selector'", "trigger", "set trigger to the input (Line0, Line1 or Line2) the encoder is wired to"},
      {"'trigger'", "trigger", "set trigger to the input (Line0, Line1 or Line2) the encoder is wired to"},
      {"'encoder_divider'", "divider", "set divider to the encoder pulses per line"},
      {"'encoder_um_per_tick'", "um_per_tick",
       "set um_per_tick to the belt travel per encoder pulse, e.g. measured as the travel over 1000 pulses / 1000"},
  };
  const std::string& why = checked.error().message;
  for (const Field& f : kFields) {
    const std::string prefix = std::string("setting ") + f.setting + ": ";
    if (why.rfind(prefix, 0) == 0) return b.error(f.key, why.substr(prefix.size()) + " (" + f.fix + ")");
  }
  return scan_block.checked(checked);
}

Status parse_scan(const Block& b, ScanConfig& scan) {
  LSCAL_TRY(b.check_known({"line_clock", "encoder", "lines", "line_rate_hz", "trigger_every", "first_trigger", "chunk_lines",
                           "ring_chunks", "board", "max_lines", "chunk_compression", "max_frame_skew_ms", "line_latency_ms"}));
  if (b.has("line_clock")) {
    std::string clock;
    LSCAL_TRY(b.read("line_clock", clock, "free_running or encoder"));
    if (clock == "free_running") scan.line_clock = ScanConfig::LineClock::kFreeRunning;
    else if (clock == "encoder") scan.line_clock = ScanConfig::LineClock::kEncoder;
    else return b.error("line_clock", "'" + clock + "': expected free_running (lines at line_rate_hz) or encoder (an encoder triggers each line; then give encoder: {trigger, divider, um_per_tick})");
  }
  if (b.has("encoder") && scan.line_clock != ScanConfig::LineClock::kEncoder)
    return b.error("encoder", "given, but line_clock is free_running (set line_clock: encoder to scan with it, or remove the block)");
  if (scan.line_clock == ScanConfig::LineClock::kEncoder) {
    if (!b.has("encoder"))
      return b.error("encoder", "missing: line_clock encoder needs encoder: {trigger: Line1, divider: 1, um_per_tick: ...} (the input it is wired to, pulses per line, belt travel per pulse)");
    auto encoder = b.child("encoder");
    if (!encoder) return encoder.error();
    LSCAL_TRY(parse_scan_encoder(b, *encoder, scan));
  }
  LSCAL_TRY(b.integer("max_lines", scan.max_lines, Limits::closed(2, 100000000)));
  LSCAL_TRY(b.integer("lines", scan.lines, Limits::closed(2, scan.max_lines)));
  LSCAL_TRY(b.number("line_rate_hz", scan.line_rate_hz, Limits::closed(1, 1e6)));
  LSCAL_TRY(b.integer("trigger_every", scan.trigger_every, Limits::closed(1, 1 << 30)));
  LSCAL_TRY(b.integer("first_trigger", scan.first_trigger, Limits::closed(0, 1 << 30)));
  LSCAL_TRY(b.integer("chunk_lines", scan.chunk_lines, Limits::closed(1, 1 << 20)));
  LSCAL_TRY(b.integer("ring_chunks", scan.ring_chunks, Limits::closed(1, 4096)));
  LSCAL_TRY(b.integer("chunk_compression", scan.chunk_compression, Limits::closed(0, 1)));
  LSCAL_TRY(b.number("max_frame_skew_ms", scan.max_frame_skew_ms, Limits::closed(0, 10000)));
  LSCAL_TRY(b.number("line_latency_ms", scan.line_latency_ms, Limits::closed(0, 1000)));
  if (b.has("board")) {
    auto board = b.child("board");
    if (!board) return board.error();
    LSCAL_TRY(board->check_known({"inner_cols", "inner_rows", "square_mm"}));
    LSCAL_TRY(board->integer("inner_cols", scan.board.inner_cols, Limits::closed(2, 1000)));
    LSCAL_TRY(board->integer("inner_rows", scan.board.inner_rows, Limits::closed(2, 1000)));
    double square_mm = scan.board.square * 1e3;
    LSCAL_TRY(board->number("square_mm", square_mm, Limits::closed(0.1, 1e4)));
    scan.board.square = square_mm * 1e-3;
  }
  return Status::ok();
}

// An encoder scan on the simulated rig: the simulated belt's encoder drives an in-memory line of
// its own, counted by acquire's simulated line camera (encoder_line) or wired to the simulated
// GigE camera's Line1 (encoder_line, default encoder; its Line0 is trigger_line, which the trigger
// output pulses for the frames, and nothing is wired to its Line2).
Status check_simulated_encoder(const Block& top, const DaemonConfig& c) {
  if (c.scan.line_clock != ScanConfig::LineClock::kEncoder) return Status::ok();
  const acquire::BackendSpec& line = c.devices.line_camera;
  const bool gige = acquire::is_simulated_gige_camera(line);
  if (!gige && line.backend != "simulated") return Status::ok();
  const std::string trigger_line = line.settings.string_or("trigger_line", "trigger");
  const std::string encoder_line = line.settings.string_or("encoder_line", gige ? "encoder" : "");
  if (encoder_line.empty() || encoder_line == trigger_line)
    return top.error("devices.line_camera.encoder_line", (encoder_line.empty() ? std::string("missing") : "'" + encoder_line + "' is the trigger_line") +
                                                          ": an encoder scan on the simulated rig needs the in-memory line the simulated "
                                                          "belt's encoder drives, other than trigger_line (e.g. encoder_line: encoder)");
  if (gige && c.scan.encoder.trigger != acquire::TriggerSource::kLine1)
    return top.error("scan.encoder.trigger",
                     std::string(acquire::to_string(c.scan.encoder.trigger)) +
                         (c.scan.encoder.trigger == acquire::TriggerSource::kLine0
                              ? ": the simulated GigE camera's Line0 is its trigger_line '" + trigger_line + "', which the trigger output pulses"
                              : std::string(": nothing is wired to the simulated GigE camera's Line2")) +
                         "; the simulated belt's encoder is wired to its Line1 (encoder_line '" + encoder_line + "'): set trigger: Line1");
  return Status::ok();
}

}  // namespace

acquire::LineScanConfig ScanConfig::line_camera(const acquire::LineScanConfig& capture) const {
  acquire::LineScanConfig c = capture;
  if (line_clock == LineClock::kEncoder) {
    c.trigger = encoder.trigger;
    c.trigger_selector = acquire::TriggerSelector::kLineStart;
    c.encoder_divider = encoder.divider;
    c.encoder_um_per_tick = encoder.um_per_tick;
  } else {
    c.trigger = acquire::TriggerSource::kFreeRunning;
    c.trigger_selector = acquire::TriggerSelector::kFrameStart;
    c.frame_rate_hz = line_rate_hz / capture.lines_per_capture;
    if (capture.line_rate_hz) c.line_rate_hz = line_rate_hz;
  }
  return c;
}

Expected<DaemonConfig> parse_daemon_config(const std::string& yaml_text, const std::string& source_name,
                                           const std::filesystem::path& directory) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return Error(ErrorCode::kParse, source_name + ": " + e.what());
  }
  DaemonConfig c;
  c.source = source_name;
  c.directory = directory;
  Block top(root, source_name, "");
  LSCAL_TRY(top.check_map());
  LSCAL_TRY(top.check_known({"control", "web", "session_root", "rig_file", "rig_id", "pattern_file", "devices", "capture",
                             "pose_quality", "quality", "guidance", "calibration", "watchdog_ms", "min_free_mb",
                             "scan", "simulation"}));

  auto control = top.child("control");
  if (!control) return control.error();
  LSCAL_TRY(parse_control(*control, c.control, directory));
  LSCAL_TRY(top.path("session_root", c.session_root, directory));
  LSCAL_TRY(top.path("rig_file", c.rig_file, directory));
  auto web = top.child("web");
  if (!web) return web.error();
  LSCAL_TRY(parse_web(*web, c.web, directory));
  if (c.web.token_file.empty()) c.web.token_file = c.rig_file.parent_path() / "web-token";
  LSCAL_TRY(top.read("rig_id", c.rig_id, "a string"));
  if (!top.has("pattern_file")) return top.error("pattern_file", "missing (a pattern YAML, e.g. patterns/li2016-simulation.yaml)");
  LSCAL_TRY(top.path("pattern_file", c.pattern_file, directory));

  if (!top.has("devices")) return top.error("devices", "missing (blocks line_camera, frame_camera, trigger, button, status_led)");
  {
    YAML::Emitter out;
    out << root["devices"];
    auto devices = acquire::parse_rig_config(out.c_str(), source_name + ": devices");
    if (!devices) return devices.error();
    c.devices = std::move(*devices);
  }

  auto capture = top.child("capture");
  if (!capture) return capture.error();
  LSCAL_TRY(parse_capture(*capture, c.stereo));

  auto pq = top.child("pose_quality");
  if (!pq) return pq.error();
  LSCAL_TRY(pq->check_known({"max_sync_skew_us", "require_all_markers"}));
  LSCAL_TRY(pq->number("max_sync_skew_us", c.pose_quality.max_sync_skew_us, Limits::closed(0, 1e7)));
  LSCAL_TRY(pq->boolean("require_all_markers", c.pose_quality.require_all_markers));

  auto q = top.child("quality");
  if (!q) return q.error();
  LSCAL_TRY(q->check_known({"min_accepted_views", "max_variance_factor", "max_sigma_f_relative", "max_sigma_v0_px"}));
  LSCAL_TRY(q->integer("min_accepted_views", c.quality.min_accepted_views, QualityOptions::kMinAcceptedViewsLimits));
  LSCAL_TRY(q->number("max_variance_factor", c.quality.max_variance_factor, QualityOptions::kMaxVarianceFactorLimits));
  LSCAL_TRY(q->number("max_sigma_f_relative", c.quality.max_sigma_f_relative, QualityOptions::kMaxSigmaFRelativeLimits));
  LSCAL_TRY(q->number("max_sigma_v0_px", c.quality.max_sigma_v0_px, QualityOptions::kMaxSigmaV0PxLimits));
  LSCAL_TRY(top.checked(c.quality.check()));

  auto g = top.child("guidance");
  if (!g) return g.error();
  LSCAL_TRY(g->check_known({"target_f_relative", "target_v0_px", "position_mm", "working_distance_m", "hold_tolerance_distance_m",
                            "hold_tolerance_tilt_deg", "hold_tolerance_turn_deg"}));
  LSCAL_TRY(g->number("target_f_relative", c.guidance.target_f_relative, GuidanceOptions::kTargetFRelativeLimits));
  LSCAL_TRY(g->number("target_v0_px", c.guidance.target_v0_px, GuidanceOptions::kTargetV0PxLimits));
  // The user's accuracy (view_plane_accuracy.h); a session's rig file with `accuracy` overrides it.
  LSCAL_TRY(g->number("position_mm", c.guidance.accuracy.position_mm, AccuracyTarget::kPositionMmLimits));
  LSCAL_TRY(g->number("working_distance_m", c.guidance.accuracy.working_distance_m, AccuracyTarget::kWorkingDistanceMLimits));
  // How far the operator's hand may be off the advice; advice is kept recordable within it.
  LSCAL_TRY(g->number("hold_tolerance_distance_m", c.guidance.hold_tolerance_distance_m, GuidanceOptions::kHoldToleranceDistanceMLimits));
  LSCAL_TRY(g->number("hold_tolerance_tilt_deg", c.guidance.hold_tolerance_tilt_deg, GuidanceOptions::kHoldToleranceDegLimits));
  LSCAL_TRY(g->number("hold_tolerance_turn_deg", c.guidance.hold_tolerance_turn_deg, GuidanceOptions::kHoldToleranceDegLimits));
  LSCAL_TRY(top.checked(c.guidance.check()));

  auto cal = top.child("calibration");
  if (!cal) return cal.error();
  LSCAL_TRY(cal->check_known({"auto", "l1_at_high_v"}));
  LSCAL_TRY(cal->boolean("auto", c.auto_calibrate));
  LSCAL_TRY(cal->boolean("l1_at_high_v", c.l1_at_high_v));

  LSCAL_TRY(top.integer("watchdog_ms", c.watchdog_ms_fallback, Limits::closed(0, 600000)));
  int free_mb = static_cast<int>(c.min_free_bytes >> 20);
  LSCAL_TRY(top.integer("min_free_mb", free_mb, Limits::closed(0, 1 << 30)));
  c.min_free_bytes = static_cast<uint64_t>(free_mb) << 20;

  auto scan = top.child("scan");
  if (!scan) return scan.error();
  LSCAL_TRY(parse_scan(*scan, c.scan));

  if (top.has("simulation")) {
    auto sim = top.child("simulation");
    if (!sim) return sim.error();
    LSCAL_TRY(parse_simulation(*sim, c.simulation));
  }
  LSCAL_TRY(check_simulated_encoder(top, c));
  const bool simulated_devices = c.devices.line_camera.backend == "simulated" || c.devices.frame_camera.backend == "simulated";
  if (simulated_devices && !c.simulation.enabled)
    return top.error("simulation", "missing: the simulated cameras need a simulation block (poses, truth)");
  return c;
}

Expected<DaemonConfig> load_daemon_config(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text)
    return Error(ErrorCode::kNotFound, path.string() + ": cannot open the configuration file (" + text.error().message +
                                           "; pass --config FILE)");
  return parse_daemon_config(*text, path.string(), std::filesystem::absolute(path).parent_path());
}

}  // namespace lscal::daemon
