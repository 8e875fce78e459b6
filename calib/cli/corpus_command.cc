// lscal corpus: sessions of images lscal did not render (simulate/corpus.h), with their truth.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/simulate/corpus.h"

namespace lscal::cli {

namespace {

const char* kCorpusHelp = R"(usage: lscal corpus --out DIR [options]

Writes random sessions (docs/session-format.md) whose images come from an image-formation path
independent of lscal's renderer, each with truth.json (rig, poses, exact marker pixels and edges):
DIR/KIND-SEED/. Kinds (docs/method.md, "Images lscal did not render"):
  exact          each pixel the exact integral of the Gaussian-blurred image (blur before sampling)
  blur-after     exact pixel areas, then a sampled Gaussian (blur after pixel integration)
  supersampled   4 x 4 point samples per frame pixel (8 per line pixel), then a sampled Gaussian
  defocus        a uniform-disk (defocus) blur, integrated exactly
  rotated        line camera rolled ~90 deg against the frame camera, line-scan |k1| 0.03..0.1,
                 strong frame distortion
  bits12         12-bit data in 16-bit PNGs (line always, frame every other seed)
  hidden-marker  one pose with a marker hidden by the operator's hand

options:
  --out DIR        output directory (required; sessions are created inside it)
  --kind KIND      one kind, or "all" (default all)
  --sessions N     sessions per kind (default 1)
  --seed S         first seed (default 1); session i has seed S + i
  --small          the size committed under tests/data/sessions/: 480 x 360 frames, 6 poses,
                   4 lines per capture (default: 1280 x 960, 8-12 poses, 16 lines)
  --noise-seed N   the images' noise drawn from N, the scenes unchanged (default: from the
                   session's seed); the sessions are DIR/KIND-SEED-noiseN/. Sessions of one
                   scene with several noise seeds give the spread of an estimate over the noise
                   alone, to compare with its stated sigma.
)";

}  // namespace

int run_corpus(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "small"}, {"out", "kind", "sessions", "seed", "noise-seed"});
  if (!args) return report_error("corpus", args.error());
  if (args->flag("help")) {
    std::cout << kCorpusHelp;
    return kExitOk;
  }
  const auto out = args->get("out");
  if (!out) return report_error("corpus", Error(ErrorCode::kInvalidArgument, "--out DIR is required"));
  std::vector<CorpusKind> kinds = all_corpus_kinds();
  if (const std::string k = args->get_or("kind", "all"); k != "all") {
    auto kind = parse_corpus_kind(k);
    if (!kind) return report_error("corpus", kind.error().with_context("--kind"));
    kinds = {*kind};
  }
  auto sessions = args->integer("sessions", 1);
  auto seed = args->integer("seed", 1);
  if (!sessions) return report_error("corpus", sessions.error());
  if (!seed) return report_error("corpus", seed.error());
  if (*sessions < 1 || *seed < 0)
    return report_error("corpus", Error(ErrorCode::kInvalidArgument, "--sessions must be at least 1 and --seed non-negative"));
  auto noise_seed = args->integer("noise-seed", 0);
  if (!noise_seed) return report_error("corpus", noise_seed.error());
  if (*noise_seed < 0) return report_error("corpus", Error(ErrorCode::kInvalidArgument, "--noise-seed must be non-negative"));
  const CorpusSize size = args->flag("small") ? CorpusSize::small() : CorpusSize{};
  std::error_code ec;
  std::filesystem::create_directories(*out, ec);
  if (ec) return report_error("corpus", Error(ErrorCode::kIo, *out + ": " + ec.message()));
  for (CorpusKind kind : kinds)
    for (int i = 0; i < *sessions; ++i) {
      const uint64_t s = static_cast<uint64_t>(*seed) + static_cast<uint64_t>(i);
      auto session = random_corpus_session(kind, s, size);
      if (!session) return report_error("corpus", session.error());
      session->noise_seed = static_cast<uint64_t>(*noise_seed);
      const std::filesystem::path dir = std::filesystem::path(*out) / (std::string(to_string(kind)) + "-" + std::to_string(s) +
                                                                       (*noise_seed ? "-noise" + std::to_string(*noise_seed) : ""));
      if (Status st = write_corpus_session(*session, dir); !st) return report_error("corpus", st.error().with_context(dir.string()));
      std::printf("%s: %s\n", dir.string().c_str(), session->description.c_str());
    }
  return kExitOk;
}

}  // namespace lscal::cli
