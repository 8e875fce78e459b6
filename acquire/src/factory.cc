#include "lscal/acquire/factory.h"

#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/replay.h"
#include "lscal/acquire/scan_replay.h"
#include "lscal/acquire/scene_renderer.h"
#include "lscal/acquire/simulated_gige_camera.h"
#include "sim/in_memory_devices.h"
#include "sim/sim_cameras.h"
#ifdef LSCAL_WITH_ARAVIS
#include "aravis/aravis_line_scan_camera.h"
#endif
#ifdef LSCAL_WITH_V4L2
#include "v4l2/v4l2_frame_camera.h"
#endif
#ifdef LSCAL_WITH_GPIOD
#include "gpiod/gpiod_devices.h"
#endif

namespace lscal::acquire {

namespace {

constexpr const char* kRoles[] = {"line_camera", "frame_camera", "trigger", "button", "status_led"};

Expected<BackendSpec> parse_block(const YAML::Node& root, const std::string& role, const std::string& source) {
  const YAML::Node block = root[role];
  if (!block) return Error(ErrorCode::kParse, source + ": missing block '" + role + "'");
  if (!block.IsMap()) return Error(ErrorCode::kParse, source + ": '" + role + "' must be a map of settings");
  BackendSpec spec;
  spec.role = role;
  std::map<std::string, std::string> values;
  for (const auto& kv : block) {
    const std::string key = kv.first.as<std::string>();
    if (!kv.second.IsScalar())
      return Error(ErrorCode::kParse, source + ": " + role + "." + key + " must be a scalar value");
    if (key == "backend") spec.backend = kv.second.as<std::string>();
    else values[key] = kv.second.as<std::string>();
  }
  if (spec.backend.empty())
    return Error(ErrorCode::kParse, source + ": " + role + ".backend is required (one of the backends listed in docs/acquire.md)");
  spec.settings = Settings(role + " (" + spec.backend + ")", std::move(values));
  return spec;
}

Error unknown_backend(const BackendSpec& spec) {
  std::string list;
  for (const auto& b : available_backends(spec.role)) list += (list.empty() ? "" : ", ") + b;
  std::string hint;
  if (spec.backend == "aravis" || spec.backend == "v4l2" || spec.backend == "gpiod") {
    hint = "; this build has no '" + spec.backend + "' backend: reconfigure with -DLSCAL_WITH_" +
           (spec.backend == "gpiod" ? std::string("GPIOD") : spec.backend == "v4l2" ? "V4L2" : "ARAVIS") + "=ON";
  }
  return {ErrorCode::kInvalidArgument,
          spec.role + ": unknown backend '" + spec.backend + "' (available: " + list + ")" + hint};
}

Status need(bool present, const BackendSpec& spec, const char* what) {
  if (present) return Status::ok();
  return Error(ErrorCode::kInvalidArgument,
               spec.settings.context() + ": needs " + what + " in the BackendContext (the simulated rig provides it)");
}

std::string device_name(const BackendSpec& spec, const std::string& detail) {
  return spec.role + " (" + spec.backend + (detail.empty() ? "" : " " + detail) + ")";
}

const std::set<std::string> kLineConfigKeys = {"width", "lines_per_capture", "pixel_format", "exposure_us", "gain",
                                               "trigger", "line_rate_hz", "frame_rate_hz", "packet_size",
                                               "socket_buffer_bytes", "stream_thread_priority", "packet_resend", "packet_socket",
                                               "buffer_count", "trigger_selector", "encoder_divider", "encoder_um_per_tick"};
const std::set<std::string> kFrameConfigKeys = {"width", "height", "pixel_format", "frame_rate_hz",
                                                "external_trigger", "buffer_count"};
const std::set<std::string> kFaultKeys = {"latency_ms", "late_ms", "drop_triggers", "late_triggers", "fail_triggers",
                                          "trigger_line"};

std::set<std::string> keys(std::initializer_list<const std::set<std::string>*> sets,
                           std::initializer_list<const char*> extra = {}) {
  std::set<std::string> out;
  for (const auto* s : sets) out.insert(s->begin(), s->end());
  for (const char* e : extra) out.insert(e);
  return out;
}

// Replayed captures carry the recorded numbering and timing (replay.h says which field is what).
sim::Restamp replay_restamp(std::shared_ptr<ReplaySource> replay, bool line) {
  return [replay = std::move(replay), line](Capture& c) {
    if (!c.trigger_sequence) return;
    const auto e = replay->entry(*c.trigger_sequence);
    if (!e) return;
    const int64_t live_trigger_ns = c.device_timestamp_ns;
    const int64_t buffer_ns = line ? e->line_buffer_ns : e->frame_buffer_ns;
    c.sequence = e->trigger_sequence;
    c.device_timestamp_ns = buffer_ns;
    if (buffer_ns != 0 && e->trigger_ns != 0) c.host_timestamp_ns = live_trigger_ns + (buffer_ns - e->trigger_ns);
  };
}

Expected<cv::Mat> read_image(const std::filesystem::path& path) {
  cv::Mat img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (img.empty()) return Error(ErrorCode::kIo, "replay: cannot read image '" + path.string() + "'");
  return img;
}

}  // namespace

Expected<RigConfig> parse_rig_config(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return Error(ErrorCode::kParse, source_name + ": " + e.what());
  }
  if (!root.IsMap()) return Error(ErrorCode::kParse, source_name + ": expected a map with blocks line_camera, frame_camera, trigger, button, status_led");
  RigConfig config;
  BackendSpec* slots[] = {&config.line_camera, &config.frame_camera, &config.trigger, &config.button,
                          &config.status_led};
  for (size_t i = 0; i < std::size(kRoles); ++i) {
    auto spec = parse_block(root, kRoles[i], source_name);
    if (!spec) return spec.error();
    *slots[i] = std::move(*spec);
  }
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(std::begin(kRoles), std::end(kRoles), key) == std::end(kRoles))
      return Error(ErrorCode::kParse, source_name + ": unknown block '" + key + "'");
  }
  return config;
}

Expected<RigConfig> load_rig_config(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return Error(ErrorCode::kIo, path.string() + ": cannot open the rig configuration");
  std::stringstream text;
  text << in.rdbuf();
  return parse_rig_config(text.str(), path.string());
}

std::vector<std::string> available_backends(const std::string& role) {
  std::vector<std::string> out;
  if (role == "line_camera") {
#ifdef LSCAL_WITH_ARAVIS
    out.push_back("aravis");
#endif
    out.insert(out.end(), {"simulated", "replay"});
  } else if (role == "frame_camera") {
#ifdef LSCAL_WITH_V4L2
    out.push_back("v4l2");
#endif
    out.insert(out.end(), {"simulated", "replay"});
  } else {
#ifdef LSCAL_WITH_GPIOD
    out.push_back("gpiod");
#endif
    out.push_back("in_memory");
  }
  return out;
}

bool is_simulated_gige_camera(const BackendSpec& spec) {
  if (spec.backend != "aravis") return false;
  auto simulated = spec.settings.boolean_or("simulated_camera", false);
  return simulated && *simulated;
}

Expected<std::unique_ptr<LineScanCameraDevice>> make_line_scan_camera(const BackendSpec& spec,
                                                                      const BackendContext& context) {
  const Settings& s = spec.settings;
#ifdef LSCAL_WITH_ARAVIS
  if (spec.backend == "aravis") {
    Status known = s.check_known(keys({&kLineConfigKeys}, {"address", "id", "watchdog_ms", "simulated_camera",
                                                           "trigger_line", "encoder_line", "genicam_file"}));
    if (!known) return known.error();
    auto simulated = s.boolean_or("simulated_camera", false);
    if (!simulated) return simulated.error();
    if (!*simulated) {
      for (const char* key : {"trigger_line", "encoder_line", "genicam_file"})
        if (s.has(key)) return s.error(ErrorCode::kInvalidArgument, key, "only a simulated camera (simulated_camera: true) has one");
      return AravisLineScanCamera::create(spec, nullptr);
    }
    // The real backend on Aravis's fake camera, started here, rendering the simulated scene.
    if (s.has("id"))
      return s.error(ErrorCode::kInvalidArgument, "id", "a simulated camera is opened by 'address' (default 127.0.0.1)");
    Status ok = need(context.renderer && context.scene_operator, spec, "a renderer and a simulated operator");
    if (!ok) return ok.error();
    SimulatedGigeCameraOptions options;
    options.address = s.string_or("address", options.address);
    options.trigger_line = s.string_or("trigger_line", options.trigger_line);
    options.encoder_line = s.string_or("encoder_line", options.encoder_line);
    options.genicam_file = s.string_or("genicam_file", "");
    std::shared_ptr<SimulatedGigeCamera> camera = context.simulated ? context.simulated->line_camera : nullptr;
    if (camera && camera->address() != options.address) {
      return s.error(ErrorCode::kInvalidArgument, "address",
                     "the rig's simulated camera already runs on " + camera->address());
    }
    if (camera && camera->options().genicam_file != options.genicam_file)
      return s.error(ErrorCode::kInvalidArgument, "genicam_file",
                     "the rig's simulated camera already runs with " +
                         (camera->options().genicam_file.empty() ? std::string("lscal's GenICam file") : "'" + camera->options().genicam_file + "'"));
    if (!camera) {
      auto started = SimulatedGigeCamera::start(options, context.renderer, context.scene_operator, context.gpio);
      if (!started) return started.error().with_context(s.context());
      camera = *started;
      if (context.simulated) context.simulated->line_camera = camera;
    }
    BackendSpec on_fake = spec;
    on_fake.settings.set("address", options.address);
    return AravisLineScanCamera::create(on_fake, camera);
  }
#endif
  if (spec.backend == "simulated" || spec.backend == "replay") {
    Status known = s.check_known(keys({&kLineConfigKeys, &kFaultKeys}, {"encoder_line"}));
    if (!known) return known.error();
    auto plan = sim::FaultPlan::from_settings(s);
    if (!plan) return plan.error();
    sim::SimWiring wiring{context.gpio, s.string_or("trigger_line", "trigger"), s.string_or("encoder_line", "")};
    sim::SimLineScanCamera::LineProducer produce;
    sim::Restamp restamp;
    std::optional<sim::RecordedLines> recorded;
    if (spec.backend == "simulated") {
      Status ok = need(context.renderer && context.scene_operator, spec, "a renderer and a simulated operator");
      if (!ok) return ok.error();
      produce = [r = context.renderer, op = context.scene_operator](uint64_t seq, const std::vector<int64_t>& times) {
        const int lines = static_cast<int>(times.size());
        if (auto at = r->lines_at(times)) return std::move(*at);
        if (auto moving = r->moving_lines(seq, lines)) return std::move(*moving);
        return r->render_line(op->pose(), lines);
      };
    } else if (context.scan_replay) {
      produce = [scan = context.scan_replay](uint64_t seq, const std::vector<int64_t>&) { return scan->buffer_lines(seq); };
      restamp = [scan = context.scan_replay](Capture& c) { scan->restamp_line(c); };
      recorded = sim::RecordedLines{[scan = context.scan_replay](const LineScanConfig& c) { return scan->check_line_config(c); },
                                    [scan = context.scan_replay](uint64_t k) { return scan->buffer_offset_ns(k); }};
    } else {
      Status ok = need(context.replay != nullptr, spec, "a replay source");
      if (!ok) return ok.error();
      produce = [replay = context.replay](uint64_t seq, const std::vector<int64_t>&) -> Expected<cv::Mat> {
        auto entry = replay->entry(seq);
        if (!entry) return Error(ErrorCode::kNotFound, "replay: no entry for trigger " + std::to_string(seq));
        return read_image(entry->line_image);
      };
      restamp = replay_restamp(context.replay, true);
    }
    return std::unique_ptr<LineScanCameraDevice>(
        new sim::SimLineScanCamera(device_name(spec, ""), std::move(*plan), std::move(produce), wiring, std::move(restamp), std::move(recorded)));
  }
  return unknown_backend(spec);
}

Expected<std::unique_ptr<FrameCameraDevice>> make_frame_camera(const BackendSpec& spec, const BackendContext& context) {
  const Settings& s = spec.settings;
#ifdef LSCAL_WITH_V4L2
  if (spec.backend == "v4l2") {
    Status known = s.check_known(keys({&kFrameConfigKeys}, {"device"}));
    if (!known) return known.error();
    return V4l2FrameCamera::create(spec);
  }
#endif
  if (spec.backend == "simulated" || spec.backend == "replay") {
    Status known = s.check_known(keys({&kFrameConfigKeys, &kFaultKeys}));
    if (!known) return known.error();
    auto plan = sim::FaultPlan::from_settings(s);
    if (!plan) return plan.error();
    sim::SimWiring wiring{context.gpio, s.string_or("trigger_line", "trigger"), ""};
    sim::SimFrameCamera::FrameProducer produce;
    sim::SimFrameCamera::StreamedProducer streamed;
    sim::Restamp restamp;
    if (spec.backend == "simulated") {
      Status ok = need(context.renderer && context.scene_operator, spec, "a renderer and a simulated operator");
      if (!ok) return ok.error();
      produce = [r = context.renderer, op = context.scene_operator](uint64_t seq) {
        if (auto moving = r->moving_frame(seq)) return std::move(*moving);
        return r->render_frame(op->pose());
      };
      streamed = [r = context.renderer](int64_t exposure_ns) { return r->streamed_frame_at(exposure_ns); };
    } else if (context.scan_replay) {
      produce = [scan = context.scan_replay](uint64_t pulse) { return scan->frame(pulse); };
      restamp = [scan = context.scan_replay](Capture& c) { scan->restamp_frame(c); };
    } else {
      Status ok = need(context.replay != nullptr, spec, "a replay source");
      if (!ok) return ok.error();
      produce = [replay = context.replay](uint64_t seq) -> Expected<cv::Mat> {
        auto entry = replay->entry(seq);
        if (!entry) return Error(ErrorCode::kNotFound, "replay: no entry for trigger " + std::to_string(seq));
        return read_image(entry->frame_image);
      };
      restamp = replay_restamp(context.replay, false);
    }
    return std::unique_ptr<FrameCameraDevice>(
        new sim::SimFrameCamera(device_name(spec, ""), std::move(*plan), std::move(produce), wiring, std::move(restamp),
                                std::move(streamed)));
  }
  return unknown_backend(spec);
}

namespace {
Expected<std::shared_ptr<InMemoryGpioLine>> in_memory_line(const BackendSpec& spec, const BackendContext& context,
                                                           const char* default_name) {
  Status ok = need(context.gpio != nullptr, spec, "an in-memory GPIO chip");
  if (!ok) return ok.error();
  return context.gpio->line(spec.settings.string_or("line", default_name));
}
}  // namespace

Expected<std::unique_ptr<TriggerOutput>> make_trigger_output(const BackendSpec& spec, const BackendContext& context) {
  const Settings& s = spec.settings;
  auto width = s.integer_or("pulse_width_us", 100, 1, 1000000);
  if (!width) return width.error();
#ifdef LSCAL_WITH_GPIOD
  if (spec.backend == "gpiod") {
    Status known = s.check_known({"chip", "offset", "line", "active_low", "pulse_width_us"});
    if (!known) return known.error();
    return make_gpiod_trigger_output(spec, std::chrono::microseconds(*width));
  }
#endif
  if (spec.backend == "in_memory") {
    Status known = s.check_known({"line", "pulse_width_us"});
    if (!known) return known.error();
    auto line = in_memory_line(spec, context, "trigger");
    if (!line) return line.error();
    return std::unique_ptr<TriggerOutput>(new sim::InMemoryOutput<TriggerOutput>(
        *line, /*active_low=*/false, device_name(spec, s.string_or("line", "trigger")), std::chrono::microseconds(*width)));
  }
  return unknown_backend(spec);
}

Expected<std::unique_ptr<ButtonInput>> make_button_input(const BackendSpec& spec, const BackendContext& context) {
  const Settings& s = spec.settings;
  auto debounce = s.number_or("debounce_ms", 20.0, 0.0, 1000.0);
  if (!debounce) return debounce.error();
  const auto debounce_us = std::chrono::microseconds(static_cast<int64_t>(*debounce * 1000.0));
  auto active_low = s.boolean_or("active_low", false);
  if (!active_low) return active_low.error();
#ifdef LSCAL_WITH_GPIOD
  if (spec.backend == "gpiod") {
    Status known = s.check_known({"chip", "offset", "line", "active_low", "debounce_ms"});
    if (!known) return known.error();
    return make_gpiod_button_input(spec, debounce_us);
  }
#endif
  if (spec.backend == "in_memory") {
    Status known = s.check_known({"line", "active_low", "debounce_ms"});
    if (!known) return known.error();
    auto line = in_memory_line(spec, context, "button");
    if (!line) return line.error();
    return std::unique_ptr<ButtonInput>(
        new sim::InMemoryButtonInput(device_name(spec, s.string_or("line", "button")), debounce_us, *line, *active_low));
  }
  return unknown_backend(spec);
}

Expected<std::unique_ptr<StatusLed>> make_status_led(const BackendSpec& spec, const BackendContext& context) {
  const Settings& s = spec.settings;
  auto active_low = s.boolean_or("active_low", false);
  if (!active_low) return active_low.error();
#ifdef LSCAL_WITH_GPIOD
  if (spec.backend == "gpiod") {
    Status known = s.check_known({"chip", "offset", "line", "active_low"});
    if (!known) return known.error();
    return make_gpiod_status_led(spec);
  }
#endif
  if (spec.backend == "in_memory") {
    Status known = s.check_known({"line", "active_low"});
    if (!known) return known.error();
    auto line = in_memory_line(spec, context, "status_led");
    if (!line) return line.error();
    return std::unique_ptr<StatusLed>(
        new sim::InMemoryOutput<StatusLed>(*line, *active_low, device_name(spec, s.string_or("line", "status_led"))));
  }
  return unknown_backend(spec);
}

}  // namespace lscal::acquire
