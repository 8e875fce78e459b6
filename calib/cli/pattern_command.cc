// lscal pattern: the printable pattern (SVG + PDF at 1:1).
#include <iostream>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/model/pattern_print.h"

namespace lscal::cli {

namespace {
const char* kPatternHelp = R"(usage: lscal pattern [options]

Writes the calibration pattern as <out>.svg and <out>.pdf at exact 1:1 scale (print at 100%, no
fit-to-page), with a scale bar and the pattern's name and dimensions, so that the print can be
checked with a ruler. Default: the paper's real-data pattern (w = 24 cm, h = 4 cm) on A4 landscape.

options:
  --pattern FILE   pattern YAML (default: the paper's real-data pattern)
  --out PREFIX     output path without extension (default pattern)
  --scale-bar MM   length of the scale bar (default 100)
  --no-annotate    shapes only
)";
}  // namespace

int run_pattern(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "no-annotate"}, {"pattern", "out", "scale-bar"});
  if (!args) return report_error("pattern", args.error());
  if (args->flag("help")) {
    std::cout << kPatternHelp;
    return kExitOk;
  }
  auto loaded = pattern_option(*args);
  if (!loaded) return report_error("pattern", loaded.error());
  Pattern pattern = *loaded;
  PrintOptions options;
  auto bar = args->number("scale-bar", options.scale_bar_mm);
  if (!bar) return report_error("pattern", bar.error());
  options.scale_bar_mm = *bar;
  options.annotate = !args->flag("no-annotate");
  const std::string out = args->get_or("out", "pattern");
  auto svg = pattern_svg(pattern, options);
  if (!svg) return report_error("pattern", svg.error());
  auto pdf = pattern_pdf(pattern, options);
  if (!pdf) return report_error("pattern", pdf.error());
  for (const auto& [path, text] : {std::pair{out + ".svg", *svg}, std::pair{out + ".pdf", *pdf}})
    if (Status s = write_file_atomically(path, text); !s) return report_error("pattern", s.error());
  std::cout << "wrote " << out << ".svg and " << out << ".pdf (" << pattern.name << ", " << 1000 * pattern.sheet_width << " x "
            << 1000 * pattern.sheet_height << " mm)\n";
  return kExitOk;
}

}  // namespace lscal::cli
