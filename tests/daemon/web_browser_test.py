#!/usr/bin/python3
"""lscald's web console in a real browser (docs/daemon.md, "Web console").

Headless Chromium from Debian, driven through chromedriver (Debian's chromium-driver) by Selenium
(Debian's python3-selenium), against lscald on the simulated rig, in a private network namespace
(the script re-executes itself under `unshare -n` like tests/support/netns_main.cc; the rig's line
camera is then Aravis on its fake GigE camera). Steps, each checked:

  the page loads read-only and shows the daemon's state; requests without the token (401) and, once
  logged in, with a wrong CSRF token (403) are refused and nothing runs; the session cookie is
  HTTP-only; a new session and a click on Capture record a pose and the page shows its verdict,
  the frame image with markers, pattern and cut, and the line profile with its edges, without a
  reload; after three poses sigma(f), sigma(v0) and the advice are drawn; Calibrate shows the
  result and a link to report.html, which is served; Scan records a scan of the simulated conveyor
  and the page shows it with the daemon's usability advice.

Measured and printed: how long each daemon event took to show in the page (the daemon's publish
time, wall clock, to the page's DOM update, same machine). The CI assertion is that every event
arrives and is shown within 2 s (push, not polling: a loaded machine stays far below); with
LSCAL_WEB_STRICT=1 (bench/run_web_bench.sh) every event must show within 200 ms.

usage: web_browser_test.py LSCALD LSCALCTL SOURCE_DIR OUT_DIR WITH_ARAVIS(ON|OFF)
exit: 0 pass, 1 fail, 77 skip (the reason is printed)
"""
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

SKIP = 77


def skip(why):
    print(f"SKIP: {why}")
    sys.exit(SKIP)


def reexec_in_netns():
    if os.environ.get("LSCAL_IN_NETNS") or os.environ.get("LSCAL_NETNS_UNAVAILABLE"):
        return
    if subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode == 0:
        os.environ["LSCAL_IN_NETNS"] = "1"
        os.execvp("unshare", ["unshare", "-n", "--", "sh", "-c", 'ip link set lo up && exec "$0" "$@"', sys.executable, *sys.argv])
    os.environ["LSCAL_NETNS_UNAVAILABLE"] = "cannot create a private network namespace here"


def main():
    lscald, lscalctl, source, out, with_aravis = sys.argv[1:6]
    reexec_in_netns()
    for path, package in (("/usr/bin/chromium", "chromium"), ("/usr/bin/chromedriver", "chromium-driver")):
        if not os.path.exists(path):
            skip(f"{path} is missing (Debian package {package}, in .ci/packages.txt)")
    try:
        import yaml
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        from selenium.webdriver.common.by import By
        from selenium.webdriver.support.ui import WebDriverWait
    except ImportError as e:
        skip(f"{e} (Debian packages python3-selenium, python3-yaml)")

    os.makedirs(out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="lscal-web-browser-")
    config = yaml.safe_load(open(os.path.join(source, "config/simulated.yaml")))
    aravis = with_aravis == "ON" and os.environ.get("LSCAL_IN_NETNS") == "1"
    if not aravis:
        print("note: no Aravis in this build or no private network namespace: the line camera is acquire's simulated backend")
        line = config["devices"]["line_camera"]
        line["backend"] = "simulated"
        line.pop("simulated_camera", None)
        line.pop("watchdog_ms", None)
    sock = os.path.join(work, "lscald.sock")
    config["control"]["socket"] = sock
    config["session_root"] = os.path.join(work, "sessions")
    config["rig_file"] = os.path.join(work, "rig.yaml")
    config["pattern_file"] = os.path.join(source, "config/patterns/li2016-simulation.yaml")
    config["web"].update({"enabled": True, "port": 0, "token_file": os.path.join(work, "web-token")})
    config["calibration"]["auto"] = False  # the test clicks Calibrate
    config_path = os.path.join(work, "lscald.yaml")
    yaml.safe_dump(config, open(config_path, "w"))

    log = open(os.path.join(out, "lscald.log"), "w")
    daemon = subprocess.Popen([lscald, "--config", config_path], stderr=log)
    driver = None
    failures = []

    def check(ok, what):
        print(("ok    " if ok else "FAIL  ") + what, flush=True)
        if not ok:
            failures.append(what)
        return ok

    def ctl(*args):
        r = subprocess.run([lscalctl, "--socket", sock, "--json", *args], capture_output=True, text=True, timeout=120)
        return json.loads(r.stdout.splitlines()[0]) if r.stdout else {}

    try:
        for _ in range(1500):
            if os.path.exists(sock) and ctl("status").get("ok"):
                break
            if daemon.poll() is not None:
                raise RuntimeError("lscald exited: " + open(log.name).read())
            time.sleep(0.02)
        url = ctl("status")["result"]["web"]["url"]
        token = ctl("web-token")["result"]["token"]

        options = webdriver.ChromeOptions()
        options.binary_location = "/usr/bin/chromium"
        for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                     "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
                     "--window-size=412,915", f"--user-data-dir={os.path.join(work, 'chromium')}"):
            options.add_argument(flag)
        driver = webdriver.Chrome(service=Service(executable_path="/usr/bin/chromedriver"), options=options)
        driver.set_script_timeout(60)
        wait = WebDriverWait(driver, 180, poll_frequency=0.05)
        text = lambda css: driver.find_element(By.CSS_SELECTOR, css).text
        count = lambda css: len(driver.find_elements(By.CSS_SELECTOR, css))

        def click(css):  # as a person would: scrolled into view (clear of the sticky header), then clicked
            e = driver.find_element(By.CSS_SELECTOR, css)
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", e)
            e.click()

        shot = lambda name, css=None: (css and driver.execute_script("document.querySelector(arguments[0]).scrollIntoView()", css),
                                       driver.save_screenshot(os.path.join(out, name)))
        fetch = lambda path, headers: driver.execute_async_script(
            "const done = arguments[arguments.length - 1];"
            "fetch(arguments[0], {method: 'POST', credentials: 'same-origin', headers: arguments[1], body: '{}'})"
            ".then(r => done(r.status)).catch(e => done(String(e)));", path, headers)

        driver.get(url)
        wait.until(lambda d: text("#state") == "Idle")
        driver.execute_script("window.lscalSameDocument = 42")  # gone if the page ever reloads
        check(driver.find_element(By.ID, "login-card").is_displayed() and not driver.find_element(By.ID, "controls").is_displayed(),
              "the page loads read-only (login form, no controls) and shows the daemon's state (Idle)")
        shot("console-idle.png")

        check(fetch("/api/new-session", {"Content-Type": "application/json"}) == 401,
              "a state change without the token is refused (401)")
        driver.find_element(By.ID, "token").send_keys(token)
        click("#login button")
        wait.until(lambda d: text("#role") == "operator")
        check(driver.find_element(By.ID, "controls").is_displayed(), "logged in with the token: the operator's controls show")
        wait.until(lambda d: not d.find_element(By.CSS_SELECTOR, "#new-session button").get_attribute("disabled"))
        check(driver.find_element(By.ID, "capture").get_attribute("disabled") is not None and
              driver.find_element(By.ID, "scan").get_attribute("disabled") is not None,
              "Idle: Capture and Scan are disabled and New session enabled, as the state table says (GET /api/commands)")
        check("lscal_session" not in driver.execute_script("return document.cookie"),
              "the session cookie is HTTP-only (page scripts cannot read it)")
        check(fetch("/api/new-session", {"Content-Type": "application/json", "X-CSRF-Token": "0" * 64}) == 403,
              "logged in, a state change with a wrong CSRF token is refused (403)")
        check(ctl("status")["result"]["state"] == "Idle", "nothing ran: the daemon is still Idle")

        driver.find_element(By.ID, "session-name").send_keys("browser1")
        click("#new-session button")
        wait.until(lambda d: text("#state") == "Armed" and "browser1" in text("#session"))
        check(True, "New session: the page shows Armed and the session")

        for i in range(1, 4):
            click("#capture")
            if i == 1:
                wait.until(lambda d: text("#state") in ("Capturing", "Measuring") or count('#poses tr[data-pose="p1"]'))
                shot("console-capturing.png")
            wait.until(lambda d: count(f'#poses tr[data-pose="p{i}"]') == 1 and text("#state") == "Armed")
            wait.until(lambda d: f"p{i}:" in text("#frame-note"))
            if i == 1:
                check(count("#frame-overlay circle.marker") == 6 and count("#frame-overlay polygon.triangle") == 3 and
                      count("#frame-overlay line.cut") == 1 and count("#frame-overlay circle.cut-point") == 6,
                      "Capture: the frame image shows 6 markers, the pattern's 3 triangles and the view plane's cut (6 points)")
                check(count("#profile polyline.trace") == 1 and count("#profile line.edge") == 6 and "noise" in text("#profile-note"),
                      "the line profile shows with its 6 edges and the per-line noise")
                check(driver.find_element(By.ID, "frame-image").get_attribute("src").startswith("data:image/jpeg;base64,"),
                      "the downscaled frame image is shown")
                check("good" in text('#poses tr[data-pose="p1"]'), "the pose's verdict is shown (good)")
                shot("console-pose.png", "#frame")
        check(driver.execute_script("return window.lscalSameDocument") == 42, "three captures, no reload of the page")
        wait.until(lambda d: count("#sigma-chart polyline") == 2 and count("#advice-drawing line.pattern") == 2)
        check("σ(f)" in text("#sigmas") and "px" in text("#sigmas") and text("#advice") != "",
              "after three poses: sigma(f), sigma(v0) and the advice as text and as a drawing")
        shot("console-guidance.png", "#advice")

        click("#calibrate")
        wait.until(lambda d: text("#state") == "Calibrating" or d.find_element(By.ID, "result-card").is_displayed())
        shot("console-calibrating.png")
        wait.until(lambda d: d.find_element(By.ID, "result-card").is_displayed() and text("#state") == "Armed")
        result = ctl("result")["result"]
        check(f"{result['f_px']:.2f}" in text("#result"), f"Calibrate: the result shows (f = {result['f_px']:.2f} px as lscalctl result says)")
        report = driver.find_element(By.ID, "report-link").get_attribute("href")
        check(report.endswith("/sessions/browser1/report.html"), "the result links to report.html")
        status = driver.execute_async_script(
            "const done = arguments[arguments.length - 1]; fetch(arguments[0]).then(r => done(r.status));", report)
        check(status == 200, "report.html is served")
        shot("console-result.png", "#result-card")

        click("#scan")
        wait.until(lambda d: text("#state") == "Scanning" or d.find_element(By.ID, "scan-card").is_displayed())
        wait.until(lambda d: d.find_element(By.ID, "scan-card").is_displayed() and text("#state") == "Armed")
        last_scan = ctl("status")["result"]["last_scan"]
        check("s001" in text("#scan-note") and text("#scan-advice") == last_scan["motion"]["advice"],
              f"Scan: the page shows scan s001, {'usable' if last_scan['usable'] else 'not usable'}, with the daemon's advice")
        check(driver.find_element(By.ID, "scan").get_attribute("disabled") is None, "Scan is enabled again in Armed")
        shot("console-scan.png", "#scan-card")
        driver.set_window_size(1280, 900)
        driver.execute_script("window.scrollTo(0, 0)")
        shot("console-laptop.png")
        check(driver.execute_script("return window.lscalSameDocument") == 42, "the whole session ran without a reload")

        timings = driver.execute_script("return window.lscalTimings")
        events = [t for t in timings if t["event"] != "status"]
        names = {t["event"] for t in events}
        check({"state", "session", "pose", "result"} <= names, f"the page got the daemon's events ({sorted(names)})")
        lat = sorted(t["shown_ms"] - t["published_ms"] for t in events)
        if lat:
            p95 = lat[min(len(lat) - 1, int(0.95 * len(lat)))]
            print(f"event to page: {len(lat)} events, median {statistics.median(lat):.0f} ms, p95 {p95} ms, max {lat[-1]} ms "
                  f"(target 200 ms); load: {open('/proc/loadavg').read().split()[0:3]}")
            check(lat[-1] < 2000, "every event is shown within 2 s (CI bound; the 200 ms figure is printed above)")
            if os.environ.get("LSCAL_WEB_STRICT") == "1":
                check(lat[-1] <= 200, "strict: every event is shown within 200 ms")
    except Exception as e:  # a failed wait, a dead daemon: say what the page showed
        failures.append(repr(e))
        print(f"FAIL  {e!r}")
        if driver:
            driver.save_screenshot(os.path.join(out, "failure.png"))
            print("page state:", driver.find_element(By.ID, "state").text, "| message:", driver.find_element(By.ID, "message").text)
    finally:
        if driver:
            driver.quit()
        daemon.terminate()
        code = daemon.wait(timeout=60)
        check(code == 0, f"lscald exited {code}")
        shutil.rmtree(work, ignore_errors=True)
    print(f"{len(failures)} failed" if failures else "all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
