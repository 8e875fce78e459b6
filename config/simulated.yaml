# lscald's embedded default: the simulated rig. The line-scan camera is the Aravis backend on an
# in-process fake GigE camera, the frame camera acquire's simulated backend; both render the
# pattern with lscal's physically based renderer (render.h) at the poses a simulated operator
# presents (the paper's first, then where the guidance advises); trigger, button and LED are
# in-memory GPIO lines wired like a harness. A real rig needs only another file like this one
# (see rig.example.yaml).
#
# $STATE_DIRECTORY and $RUNTIME_DIRECTORY are set by systemd (StateDirectory=lscal,
# RuntimeDirectory=lscal); ./demo.sh sets them to a scratch directory.

control:
  socket: $RUNTIME_DIRECTORY/lscald.sock
  mode: "0660"
  max_request_bytes: 65536
  max_requests_per_s: 50     # per connection; more get a rate_limited error

# The web console for a phone or laptop (docs/daemon.md, "Web console"). Off by default. The
# read-only page is open to whoever reaches the address; capture, calibrate & co. need the operator
# token (`lscalctl web-token`). Under systemd the unit has no network of its own: enable
# lscald-web.socket, which listens for it (edit its ListenStream= to reach it from the rig's network).
web:
  enabled: false
  address: 127.0.0.1         # 0.0.0.0: every interface
  port: 8080
  # token_file: web-token beside rig_file (here $STATE_DIRECTORY), created (mode 0600) on first start
  max_request_bytes: 16384
  max_requests_per_s: 20     # per connection; more get 429
  max_clients: 64

session_root: $STATE_DIRECTORY/sessions
rig_file: $STATE_DIRECTORY/rig.yaml        # created from the simulated truth on first start
rig_id: simulated-rig
pattern_file: patterns/li2016-simulation.yaml

devices:
  # The real Aravis backend (GigE Vision: GVCP control, GVSP stream, heartbeat) against Aravis's
  # fake camera, started in-process on 127.0.0.1 and rendering the line profile of the pose the
  # operator holds. lscald must then run in a private network namespace whose only interface is
  # loopback, lo up: unshare -n sh -c 'ip link set lo up && exec lscald ...' (demo.sh does).
  line_camera:
    backend: aravis
    simulated_camera: true
    width: 2048
    lines_per_capture: 8
    pixel_format: Mono8
    trigger: Line0          # fired by the trigger output below
    trigger_line: trigger   # the in-memory line that plays the Line0 wire
    encoder_line: encoder   # ... and the Line1 wire: the simulated belt's encoder (encoder scans)
    watchdog_ms: 500
  frame_camera:
    backend: simulated
    width: 1600
    height: 1200
    pixel_format: GREY
    external_trigger: true
    trigger_line: trigger
  trigger:    { backend: in_memory, line: trigger, pulse_width_us: 100 }
  button:     { backend: in_memory, line: button, debounce_ms: 20 }
  status_led: { backend: in_memory, line: status_led }

capture:
  frame_sync: triggered
  line_timeout_ms: 20000     # the renderer, not the link, sets these on the simulated rig
  frame_timeout_ms: 20000

pose_quality:
  max_sync_skew_us: 1000
  require_all_markers: false   # true: a frame image missing a marker rejects the pose

quality:
  min_accepted_views: 3
  max_variance_factor: 25
  max_sigma_f_relative: 0.01
  max_sigma_v0_px: 25

guidance:
  target_f_relative: 0.0006  # "enough" when sigma(f)/f and sigma(v0) are predicted below these
  target_v0_px: 2.0
  # The accuracy the user needs instead (0: the sigma targets above): the 1-sigma position error
  # on the view plane at working_distance_m, at every sensor position (a session's rig file
  # `accuracy` overrides it).
  position_mm: 0
  working_distance_m: 1.0
  # How far the operator may hold a pose off the advice (each way): only poses the rig still records
  # anywhere within it are advised (docs/method.md, "Advice the operator can hold").
  hold_tolerance_distance_m: 0.03
  hold_tolerance_tilt_deg: 5
  hold_tolerance_turn_deg: 5

calibration:
  auto: true
  l1_at_high_v: false

watchdog_ms: 0
min_free_mb: 64

# lscalctl scan [--lines N]: the line camera streams free running at line_rate_hz (here 250 frames
# of 8 lines a second from the fake GigE camera) while the frame camera is triggered every
# trigger_every lines; the scan goes to SESSION/scans/sNNN in chunks (docs/session-format.md).
# An encoder instead of the line rate (docs/daemon.md, "Encoder scans"):
#   line_clock: encoder
#   encoder: { trigger: Line1, divider: 2, um_per_tick: 200 }   # input, pulses per line, travel per pulse
# switches the line camera to LineStart on that input for the scan, a line every `divider` pulses
# (the camera's TriggerDivider; static poses keep FrameStart on Line0). On this rig the simulated
# belt's encoder drives the line camera's Line1 (encoder_line) at simulation.conveyor's speed,
# varying by speed_variation.
scan:
  lines: 600
  line_rate_hz: 2000
  trigger_every: 100
  first_trigger: 50
  chunk_lines: 256
  ring_chunks: 8
  chunk_compression: 1       # the chunks' PNGs: 1 compresses, 0 stores them (fast line rates)
  max_frame_skew_ms: 0       # a streaming frame camera (external_trigger: false): the farthest frame a pulse takes (0: a frame period)
  line_latency_ms: 0         # the line camera's buffer arrival after its last line's exposure (used only where its timestamps are not on a host clock; the fake GigE camera's are)
  board: { inner_cols: 9, inner_rows: 6, square_mm: 20 }   # the chessboard the conveyor carries

simulation:
  # guided: the operator holds the pattern where the guidance advises next (with hand-held
  # jitter); the listed paper poses are shown only until the guidance can advise (3 good poses).
  # list: the listed poses in order.
  operator: guided
  poses: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  jitter: { translation_mm: 2.0, rotation_deg: 0.5 }   # sigma per axis, seeded by `seed`
  seed: 1
  blur_sigma_px: 1.0
  read_noise_dn: 2.0
  bit_depth: 8
  truth: { f_px: 5000, v0_px: 1024, k1: 0.001 }
  # The conveyor that carries the chessboard past the rig during a scan: 0.8 m/s at 2000 lines/s is
  # 0.4 mm per line; the direction is in the line camera's frame (x crosses the view plane).
  # speed_variation (relative, default 0) and variation_period_s vary the belt's speed under an
  # encoder scan: its lines stay equally spaced in travel whatever the speed.
  conveyor: { speed_mm_per_s: 800, direction: [0.995, 0.05, 0.087] }
