# lscal rig file: units are in the key names (_px pixels, _m metres, _rad radians, _um micrometres)
format: lscal-rig
format_version: 1
rig_id: replay-rig
frame_camera:
  model: opencv  # pinhole + OpenCV distortion
  image_width_px: 560
  image_height_px: 420
  fx_px: 850
  fy_px: 850
  cx_px: 279.5
  cy_px: 209.5
  distortion:
    k1: 0
    k2: 0
    p1: 0
    p2: 0
    k3: 0
line_camera:
  sensor_pixels: 2048
  nominal:
    f_px: 5000
    v0_px: 1024
