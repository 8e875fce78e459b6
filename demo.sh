#!/usr/bin/env bash
# The one-command demo (fresh Debian 12): installs what is missing, builds lscald and lscalctl,
# starts the daemon on the simulated rig (config/simulated.yaml: the Aravis backend on an
# in-process fake GigE camera, so inside a private network namespace with loopback up), drives
# captures through lscalctl while printing each pose's quality and the guidance for the next one
# (which the simulated operator follows), lets the daemon calibrate headless when the guidance
# says the poses are enough, and prints the result beside the simulated truth with the path of report.html;
# then records one scan of a chessboard on the simulated conveyor and prints its motion (V, the
# along-track pixel size, the line rate for square pixels) beside the conveyor's truth, with the
# path of the rectified scan.
#   ./demo.sh [OUT_DIR]      (default out/demo; the session, result and report land under it)
set -euo pipefail
cd "$(dirname "$0")"
.ci/deps.sh
build=${LSCAL_BUILD_DIR:-build/release}
# The simulated rig's line camera is the Aravis backend on Aravis's fake GigE camera.
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLSCAL_WITH_ARAVIS=ON >/dev/null
cmake --build "$build" -j "$(nproc)" --target lscald lscalctl

out=$(realpath -m "${1:-out/demo}")
rm -rf "$out"
mkdir -p "$out/state" "$out/run"
export STATE_DIRECTORY="$out/state" RUNTIME_DIRECTORY="$out/run"
lscald=$build/firmware_host/daemon/lscald
ctl() { "$build"/firmware_host/ctl/lscalctl --socket "$out/run/lscald.sock" --json "$@"; }
field() { python3 -c 'import json,sys; d=json.loads(sys.stdin.readline()); exec(sys.argv[1])' "$1"; }

# The fake GigE camera answers discovery broadcasts and binds 127.0.0.1:3956, so lscald runs in a
# network namespace of its own whose only interface is loopback, brought up inside (the control
# socket is a file, so lscalctl outside still reaches it). As root: `unshare -n`; otherwise a user
# namespace too (`unshare -rn`, Debian 12 allows it by default). Without either the demo stops:
# it never runs the fake camera on the host network.
if unshare -n true 2>/dev/null; then isolate=(unshare -n --)
elif unshare -rn true 2>/dev/null; then isolate=(unshare -rn --)
else
  echo "demo: cannot create a private network namespace (unshare -n needs root, unshare -rn unprivileged" >&2
  echo "      user namespaces: sysctl kernel.unprivileged_userns_clone=1). lscald's simulated line camera is a" >&2
  echo "      GigE Vision fake that must not run on the host network; run the demo as root or enable them." >&2
  exit 1
fi
config=${LSCAL_CONFIG:-config/simulated.yaml}
"${isolate[@]}" sh -c 'ip link set lo up && exec "$0" "$@"' "$lscald" --config "$config" 2> "$out/lscald.log" &
daemon=$!
trap 'kill "$daemon" 2>/dev/null || true; wait "$daemon" 2>/dev/null || true' EXIT
for _ in $(seq 100); do ctl status >/dev/null 2>&1 && break; sleep 0.1; done
ctl status >/dev/null || { cat "$out/lscald.log"; exit 1; }

session="demo-$(date -u +%Y%m%dT%H%M%SZ)"
ctl new-session "$session" >/dev/null
echo "session $session: the simulated operator shows the pattern; lscald measures each pose at once"
# A guided operator follows the advice until the guidance says enough (at most 30 poses); a
# listed one shows simulation.poses once.
poses=$(ctl status | field 'o = d["result"]["operator"]; print(30 if o["mode"] == "guided" else o["poses"])')
ctl status | field 'o = d["result"]["operator"]; print("  operator (%s) holds: %s" % (o["mode"], o["holding"]["instruction"]))'
for i in $(seq "$poses"); do
  ctl capture | field '
r = d.get("result") or {}
if not d.get("ok"): print("  capture failed:", d["error"]["message"]); sys.exit(0)
q, p = r["quality"], r.get("progress", {})
verdict = "good" if q["accepted"] else "REJECTED (" + "; ".join(q["problems"]) + ")"
sig = ""
if p.get("sigma_f_px") is not None: sig = "  predicted sigma(f) %.2f px, sigma(v0) %.2f px" % (p["sigma_f_px"], p["sigma_v0_px"])
print("  pose %-3s %s: %d/%d markers, %d/%d edges%s" % (q["pose"], verdict, q["markers"], q["markers_expected"], q["edges"], q["edges_expected"], sig))
print("           advice:", p.get("advice", ""))
if p.get("enough"): sys.exit(10)
o = r.get("operator") or {}
if o.get("source") == "advice": print("           the operator follows it")
elif o: print("           the operator shows %s instead (simulation.poses)" % o["instruction"])
sys.exit(0)' && continue
  echo "guidance: enough poses -- lscald calibrates on its own"; break
done
# Wait for the automatic calibration, or ask for one after the last pose.
state=$(ctl status | field 'print(d["result"]["state"])')
if [ "$state" != Calibrating ] && ! ctl status | field 'sys.exit(0 if "result" in d["result"] else 1)'; then
  ctl calibrate >/dev/null || true
fi
for _ in $(seq 600); do
  [ "$(ctl status | field 'print(d["result"]["state"])')" = Armed ] && break; sleep 0.5
done
ctl status | field '
s = d["result"]; r = s.get("result"); t = s["truth"]
if not r: print("no result:", s); sys.exit(1)
def row(name, est, sig, truth):
    sig_s = "%.3f" % sig if sig is not None else "n/a"
    print("  %-4s %12.3f +- %-8s truth %10.3f   error %+.3f (%s sigma)" % (name, est, sig_s, truth, est - truth,
          "%.1f" % (abs(est - truth) / sig) if sig else "n/a"))
print("result (%s, %d views accepted, quality %s):" % (r["distortion_model"], len(r["accepted_views"]), "passed" if r["quality_passed"] else "FAILED"))
row("f", r["f_px"], r["sigma_f_px"], t["f_px"])
row("v0", r["v0_px"], r["sigma_v0_px"], t["v0_px"])
print("  k    estimated", ["%.2e" % k for k in r["k"]], " truth", ["%.2e" % k for k in t["k"]])
for w in r["warnings"]: print("  warning:", w)
print("  " + r["rig_message"])
print("report:", r["report_html"])'
# One short scan of the moving target (config: simulation.conveyor, scan): the line camera streams
# while the frame camera is triggered every scan.trigger_every lines; lscald checks the scan's motion
# through the rig file's new calibration at once.
echo "scan: the simulated conveyor carries a chessboard past the rig; lscald records one scan"
ctl scan > "$out/scan.json" || true
ctl status > "$out/status.json"
python3 - "$out/scan.json" "$out/status.json" <<'PY'
import json, sys
d = json.loads(open(sys.argv[1]).readline()); s = json.loads(open(sys.argv[2]).readline())["result"]
if not d.get("ok"): print("  scan failed:", d["error"]["message"]); sys.exit(1)
r = d["result"]; m = r["motion"]; t = s["truth"]["conveyor"]
print("  scan %s: %d lines at %g lines/s, %d lost, %d of %d frames, %s" % (r["scan"], r["lines"], t["line_rate_hz"], r["lost_lines"],
      r["frames"], r["frames"] + r["frames_missing"], r["status"]))
print("  usable: %s%s" % ("yes" if m["usable"] else "NO", "" if m["usable"] else " (" + "; ".join(m["problems"]) + ")"))
print("  guidance:", m["advice"])
if "velocity_mm_per_line" not in m: sys.exit(1)
def row(name, q, truth, unit):
    est, sig = q["value"], q["sigma"]
    z = "%.1f sigma" % (abs(est - truth) / sig) if sig else "n/a"
    print("  %-22s %12.6f +- %-10.2g truth %12.6f %-8s error %+.2g (%s)" % (name, est, sig or float("nan"), truth, unit, est - truth, z))
for i, c in enumerate("xyz"): row("V_" + c, m["velocity_mm_per_line"][i], t["velocity_mm_per_line"][i], "mm/line")
row("along-track pixel", m["along_track_mm_per_line"], t["along_track_mm_per_line"], "mm/line")
row("square-pixel line rate", m["square_pixel_line_rate_hz"], t["square_pixel_line_rate_hz"], "Hz")
print("  (sigmas include the static calibration's uncertainty)" if m.get("static_uncertainty_included") else "  (sigmas conditional on the static calibration)")
print("rectified scan:", m.get("rectified_image"))
PY
ctl shutdown >/dev/null
wait "$daemon" 2>/dev/null || true
trap - EXIT
