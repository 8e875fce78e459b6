format: lscal-rig
format_version: 1
rig_id: bench-rig-1
frame_camera:
  id: v4l2:/dev/video0        # optional
  model: opencv               # pinhole + OpenCV distortion (the only model of version 1)
  image_width_px: 1600
  image_height_px: 1200
  fx_px: 3000
  fy_px: 3000
  cx_px: 800                  # pixel centres at integer coordinates, as in OpenCV
  cy_px: 600
  distortion: {k1: 0, k2: 0, p1: 0, p2: 0, k3: 0}   # optional; k4 k5 k6 for the rational model
line_camera:
  id: aravis:Basler-123       # optional
  sensor_pixels: 2048         # required: the width of every line-scan capture
  pixel_pitch_um: 7.0         # optional
  nominal: {f_px: 5000, v0_px: 1024}   # optional, from data sheets
calibration:                  # optional: a previous result (lscal writes it; readers may ignore it)
  f_px: 5000.0
  v0_px: 1024.0
  distortion_model: none      # none | paper_k | k1 | k1_k2 | k0_k1_k2 | k0_k1_k2_k3
  k: [0, 0, 0, 0]             # k0..k3 of v = f d(s) + v0, d(s) = s + k0 s^2 + k1 s^3 + k2 s^5 + k3 s^7
  line_from_frame: {rotation_vector_rad: [0, 0, 0], translation_m: [0, -0.1, 0]}   # x_line = R x_frame + t
  f_stddev_px: 1.2
  v0_stddev_px: 0.8
  session: 2026-12-13-bench
  calibrated_utc: 2026-12-13T13:00:00Z
