// lscal_make_replay_sessions DIR: (re)generates the replay sessions of tests/data/sessions/ into
// DIR (each session directory must not exist yet).
#include <iostream>

#include "support/replay_sessions.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: lscal_make_replay_sessions DIR\n";
    return 2;
  }
  for (const auto& spec : lscal::testing::replay_specs()) {
    const auto dir = std::filesystem::path(argv[1]) / spec.name;
    if (lscal::Status s = lscal::testing::write_replay_session(spec, dir); !s) {
      std::cerr << dir.string() << ": " << s.error().message << "\n";
      return 1;
    }
    std::cout << "wrote " << dir.string() << "\n";
  }
  return 0;
}
