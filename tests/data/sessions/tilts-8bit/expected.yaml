# Truth and tolerances of this replay session (tests/support/replay_sessions.cc generates it)
name: tilts-8bit
description: six poses at about 1 m tilted 0..+-30 deg about the pattern X axis, 8-bit images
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
