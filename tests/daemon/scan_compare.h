// Two recorded scans compared as the session format holds them (docs/session-format.md, "Scans"):
// the description, every chunk (lines, first and last line's time, the PNG byte for byte), every
// frame (trigger line, time, the PNG byte for byte), every lost range with its cause, the end; the
// order of the journal's lines (frames interleave with chunks as they arrived) is not compared.
#pragma once

#include <gtest/gtest.h>

#include "lscal/calib/core/file_io.h"
#include "lscal/calib/session/scan_directory.h"

namespace lscal::testing {

inline std::string bytes_of(const ScanDirectory& scan, const std::string& file) {
  auto b = lscal::read_file(scan.path(file));
  EXPECT_TRUE(b.has_value()) << scan.path(file);
  return b ? *b : std::string();
}

inline void expect_same_scan(const ScanDirectory& a, const ScanDirectory& b) {
  EXPECT_EQ(a.lines, b.lines);
  EXPECT_EQ(a.sensor_pixels, b.sensor_pixels);
  EXPECT_EQ(a.significant_bits, b.significant_bits);
  EXPECT_EQ(a.clock.kind, b.clock.kind);
  EXPECT_EQ(a.clock.line_rate_hz, b.clock.line_rate_hz);
  EXPECT_EQ(a.clock.metres_per_tick, b.clock.metres_per_tick);
  EXPECT_EQ(a.clock.encoder_divider, b.clock.encoder_divider);
  ASSERT_EQ(a.chunks.size(), b.chunks.size());
  for (size_t i = 0; i < a.chunks.size(); ++i) {
    SCOPED_TRACE("chunk " + std::to_string(i));
    EXPECT_EQ(a.chunks[i].file, b.chunks[i].file);
    EXPECT_EQ(a.chunks[i].first_line, b.chunks[i].first_line);
    EXPECT_EQ(a.chunks[i].lines, b.chunks[i].lines);
    EXPECT_EQ(a.chunks[i].first_ns, b.chunks[i].first_ns);
    EXPECT_EQ(a.chunks[i].last_ns, b.chunks[i].last_ns);
    EXPECT_TRUE(bytes_of(a, a.chunks[i].file) == bytes_of(b, b.chunks[i].file)) << "the chunk's PNG differs";
  }
  ASSERT_EQ(a.triggers.size(), b.triggers.size());
  for (size_t i = 0; i < a.triggers.size(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    EXPECT_EQ(a.triggers[i].line, b.triggers[i].line);
    EXPECT_EQ(a.triggers[i].timestamp_ns, b.triggers[i].timestamp_ns);
    EXPECT_TRUE(bytes_of(a, a.triggers[i].frame) == bytes_of(b, b.triggers[i].frame)) << "the frame's PNG differs";
  }
  ASSERT_EQ(a.lost.size(), b.lost.size());
  for (size_t i = 0; i < a.lost.size(); ++i) {
    EXPECT_EQ(a.lost[i].first_line, b.lost[i].first_line) << "loss " << i;
    EXPECT_EQ(a.lost[i].lines, b.lost[i].lines) << "loss " << i;
    EXPECT_EQ(a.lost[i].cause, b.lost[i].cause) << "loss " << i;
  }
  EXPECT_EQ(a.ended, b.ended);
}

}  // namespace lscal::testing
