# lscald on a real rig: a GigE Vision line-scan camera (Aravis), a V4L2 frame camera, and GPIO
# (libgpiod v1) for the trigger output, the capture button and the status LED. Copy to
# /etc/lscal/lscald.yaml, adapt, check with `lscald --check-config --config FILE`, and point the
# unit at it (systemctl edit lscald: ExecStart=... --config /etc/lscal/lscald.yaml).
# Build with -DLSCAL_WITH_ARAVIS=ON -DLSCAL_WITH_V4L2=ON -DLSCAL_WITH_GPIOD=ON.

control:
  socket: $RUNTIME_DIRECTORY/lscald.sock   # /run/lscal/lscald.sock under systemd
  group: lscal             # members may use lscalctl; the socket is mode 0660
  mode: "0660"
  max_request_bytes: 65536   # a longer request line is refused and the connection closed
  max_requests_per_s: 50     # per connection; more get a rate_limited error

# The web console (docs/daemon.md, "Web console"): the operator's phone on the rig's network.
web:
  enabled: false
  address: 0.0.0.0           # every interface; 127.0.0.1 keeps it on this machine
  port: 8080
  # token_file: web-token beside rig_file, created (mode 0600) on first start; lscalctl web-token shows it
  hostnames: []              # names the page is reached by besides IP addresses, e.g. [rig-1.local]

session_root: $STATE_DIRECTORY/sessions    # /var/lib/lscal/sessions
rig_file: $STATE_DIRECTORY/rig.yaml        # frame camera calibrated beforehand; updated by good calibrations
rig_id: bench-rig-1
pattern_file: patterns/li2016-real.yaml    # the printed pattern, measured

devices:
  line_camera:
    backend: aravis
    address: 192.168.10.2    # or id: "Basler-12345678"
    width: 2048
    lines_per_capture: 64    # lines averaged per pose (the pattern is static)
    pixel_format: Mono12
    trigger: Line0           # wired to the trigger output
    exposure_us: 200
    packet_size: 8192        # jumbo frames on the camera link
    # Receiving long scans without loss (docs/acquire.md, "Scan acquisition" and "Measured figures";
    # a loss is reported with its line range and cause: missing packets, frame-id gap, buffer underrun):
    # stream_thread_priority: 20   # SCHED_RR for Aravis's stream thread, 19 for the copy thread; 0 (default)
    #                              # = normal. Needs RestrictRealtime=no + LimitRTPRIO=20 in the unit; refused
    #                              # -> nice -10 where allowed, and the scan's transport stats say so
    # packet_socket: true          # default: an AF_PACKET ring (32 MiB) where allowed (CAP_NET_RAW), else the UDP socket
    # socket_buffer_bytes: 4194304 # UDP path: fixed receive buffer; the kernel caps it at net.core.rmem_max (raise both)
    # packet_resend: true          # default: ask the camera for missing GVSP packets again
    # buffer_count: 32             # Aravis buffers (default 16): slack before an underrun
  frame_camera:
    backend: v4l2
    device: /dev/video0
    width: 1280
    height: 720
    pixel_format: YUYV
    external_trigger: false  # most USB cameras free-run: the frame nearest the trigger is taken
  trigger:    { backend: gpiod, chip: gpiochip0, offset: 17, pulse_width_us: 100 }
  button:     { backend: gpiod, chip: gpiochip0, offset: 27, active_low: true, debounce_ms: 20 }
  status_led: { backend: gpiod, chip: gpiochip0, offset: 22 }

capture:
  frame_sync: free_running   # triggered when the frame camera takes the trigger too
  line_timeout_ms: 500
  frame_timeout_ms: 500
  max_free_running_skew_ms: 20

pose_quality:
  max_sync_skew_us: 20000    # free running: half a frame period at 25 fps
  require_all_markers: false   # true: a frame image missing a marker rejects the pose

quality:                     # a result failing these is written, but the rig file is not updated
  min_accepted_views: 3
  max_variance_factor: 25
  max_sigma_f_relative: 0.01
  max_sigma_v0_px: 25

guidance:
  target_f_relative: 0.0002
  target_v0_px: 0.5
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
  auto: true                 # calibrate as soon as the guidance says the poses are enough
  l1_at_high_v: false        # which end of the sensor sees the pattern's first line

min_free_mb: 256             # captures are refused below this free space

# lscalctl scan (docs/daemon.md, "Scans"): the line camera streams -- free running at line_rate_hz,
# or line-triggered by an encoder -- while the frame camera is pulsed every trigger_every lines. A
# V4L2 camera has no trigger input: it streams through the scan and each pulse takes the frame
# nearest it in time, at most max_frame_skew_ms away (0: one frame period); the scan says so and
# gives the largest skew. Its frames are up to that skew (plus the stream's latency) off their
# pulses' lines, a few mm at 1 m/s, so each is recorded with the scan line exposed at its own time,
# interpolated from the line camera's buffer timestamps (PTP-synchronised to the host), else from
# its buffers' least-delayed arrivals less line_latency_ms (its readout + transfer: measure it as a
# static pose's line_buffer - trigger timestamps with the line camera on the trigger), and the
# motion uses that. chunk_compression: 1 compresses the chunks' PNGs, 0 stores them (~2 us of CPU per
# 2048-px line instead of 13-60: for line rates the encoder cannot keep up with; docs/acquire.md
# "Measured figures"). The defaults:
# scan: { line_clock: free_running, lines: 600, line_rate_hz: 2000, trigger_every: 100, first_trigger: 50,
#         chunk_lines: 256, ring_chunks: 8, chunk_compression: 1, max_frame_skew_ms: 0, line_latency_ms: 0,
#         board: { inner_cols: 9, inner_rows: 6, square_mm: 20 } }
# An encoder keeps the lines equally spaced in travel whatever the belt's speed; the scan records
# {kind: encoder, metres_per_tick, encoder_divider} instead of a line rate, and the calibration
# gives the along-track travel per pulse and the divider for square pixels. Static poses keep the
# line camera's own trigger above; a scan switches it to LineStart on the encoder's input:
# scan: { line_clock: encoder, encoder: { trigger: Line1, divider: 1, um_per_tick: 50 } }
# (trigger: the camera input the encoder is wired to; divider: pulses per line; um_per_tick: belt
# travel per pulse. The Aravis backend writes the divider to the camera's TriggerDivider; a camera
# without that feature needs divider 1: divide in the camera, give the travel per divided pulse.)
