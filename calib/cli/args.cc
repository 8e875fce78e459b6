#include "args.h"

#include <cmath>
#include <cstdlib>

namespace lscal::cli {

Expected<Args> Args::parse(const std::vector<std::string>& argv, const std::set<std::string>& flags,
                           const std::set<std::string>& options) {
  Args a;
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& s = argv[i];
    if (s.rfind("--", 0) != 0 || s == "--") {
      a.positional_.push_back(s);
      continue;
    }
    std::string name = s.substr(2), value;
    const auto eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    if (flags.count(name)) {
      if (inline_value) return Error(ErrorCode::kInvalidArgument, "--" + name + " takes no value");
      a.flags_.insert(name);
    } else if (options.count(name)) {
      if (!inline_value) {
        if (i + 1 >= argv.size()) return Error(ErrorCode::kInvalidArgument, "--" + name + " needs a value");
        value = argv[++i];
      }
      a.options_[name] = value;
    } else {
      return Error(ErrorCode::kInvalidArgument, "unknown option --" + name + " (see --help)");
    }
  }
  return a;
}

std::optional<std::string> Args::get(const std::string& name) const {
  const auto it = options_.find(name);
  if (it == options_.end()) return std::nullopt;
  return it->second;
}

std::string Args::get_or(const std::string& name, const std::string& fallback) const {
  return get(name).value_or(fallback);
}

Expected<double> Args::number(const std::string& name, double fallback) const {
  const auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  const double d = std::strtod(v->c_str(), &end);
  if (end == v->c_str() || *end != '\0' || !std::isfinite(d))
    return Error(ErrorCode::kInvalidArgument, "--" + name + ": expected a number, got '" + *v + "'");
  return d;
}

Expected<int> Args::integer(const std::string& name, int fallback) const {
  const auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  const long d = std::strtol(v->c_str(), &end, 10);
  if (end == v->c_str() || *end != '\0' || d < -1000000000L || d > 1000000000L)
    return Error(ErrorCode::kInvalidArgument, "--" + name + ": expected an integer, got '" + *v + "'");
  return static_cast<int>(d);
}

Expected<Pattern> pattern_option(const Args& args) {
  if (auto file = args.get("pattern")) return load_pattern(*file);
  return Pattern::paper_real();
}

}  // namespace lscal::cli
