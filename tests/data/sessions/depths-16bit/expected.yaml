# Truth and tolerances of this replay session (tests/support/replay_sessions.cc generates it)
name: depths-16bit
description: five poses from 0.85 to 1.3 m with tilts up to 40 deg and turns, 16-bit line-scan captures of 4 lines, 8-bit frames
truth:
  f_px: 5000
  v0_px: 1024
  line_from_frame_rotation_vector_rad: [0, 0, 0]
  line_from_frame_translation_m: [0, -0.1, 0]
tolerance:
  f_px: 8
  v0_px: 6
  translation_m: 0.002
  rotation_rad: 0.002
bad_poses: []
