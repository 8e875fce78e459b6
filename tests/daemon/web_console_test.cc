// The web console against lscald as a process on the simulated rig, over real sockets
// (docs/daemon.md, "Web console"): bound to 127.0.0.1 unless configured; requests go through the
// same state table and handlers as the control socket's (the same refusal, the same pose); without
// the token or with a wrong CSRF token nothing runs; the rate, size and client limits; no path
// leaves the page's files or the session reports; the token file is private; the event stream;
// the Scan button's command; systemd's socket activation.
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include "daemon_fixture.h"
#include "lscal/daemon/control_client.h"
#include "process_fixture.h"
#include "support/web_client.h"

namespace lscal::daemon {
namespace {

using lscal::testing::HttpConnection;
using lscal::testing::HttpReply;
using testing::ctl;
using testing::DaemonProcess;
using testing::reply_of;
using testing::run;
using testing::ScratchDir;
using testing::write_simulated_config;

// lscald with the console on an ephemeral port of 127.0.0.1 (the default address).
class WebConsoleTest : public ::testing::Test {
 protected:
  void start(const std::function<void(YAML::Node&)>& edit = {}) {
    config_ = write_simulated_config(dir_.path(), [&](YAML::Node& root) {
      root["web"]["enabled"] = true;
      root["web"]["port"] = 0;
      root["web"]["token_file"] = (dir_.path() / "web-token").string();
      root["calibration"]["auto"] = false;
      if (edit) edit(root);
    });
    daemon_ = std::make_unique<DaemonProcess>(config_, dir_.path() / "lscald.log");
    ASSERT_TRUE(daemon_->wait_ready(socket())) << testing::read_text(dir_.path() / "lscald.log");
    const auto status = reply_of(run(ctl(socket()) + "status"));
    url_ = status["result"]["web"].value("url", "");
    ASSERT_FALSE(url_.empty()) << status.dump();
    const auto token = reply_of(run(ctl(socket()) + "web-token"));
    token_ = token["result"].value("token", "");
    ASSERT_EQ(token_.size(), 64u) << token.dump();
  }
  std::filesystem::path socket() const { return dir_.path() / "lscald.sock"; }
  HttpConnection connect() {
    auto c = HttpConnection::connect("127.0.0.1", lscal::testing::port_of(url_));
    EXPECT_TRUE(c) << c.error().message;
    return std::move(*c);
  }
  // Logs in; returns the headers an operator's page sends with a state change.
  std::vector<std::string> log_in(HttpConnection& c) {
    auto r = c.request("POST", "/api/login", {"Content-Type: application/json"}, R"({"token": ")" + token_ + R"("})");
    EXPECT_TRUE(r && r->status == 200) << (r ? r->body : r.error().message);
    if (!r) return {};
    const std::string cookie = r->header("set-cookie");
    return {"Content-Type: application/json", "Cookie: " + cookie.substr(0, cookie.find(';')),
            "X-CSRF-Token: " + r->json()["result"].value("csrf", "")};
  }
  nlohmann::json status() { return reply_of(run(ctl(socket()) + "status"))["result"]; }

  ScratchDir dir_{"web"};
  std::filesystem::path config_;
  std::unique_ptr<DaemonProcess> daemon_;
  std::string url_, token_;
};

TEST_F(WebConsoleTest, ListensOnLoopbackByDefaultAndServesThePage) {
  start();
  EXPECT_EQ(url_.rfind("http://127.0.0.1:", 0), 0u) << url_;
  HttpConnection c = connect();
  auto page = c.request("GET", "/");
  ASSERT_TRUE(page) << page.error().message;
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<script src=\"/console.js\""), std::string::npos);
  EXPECT_NE(page->header("content-security-policy").find("default-src 'self'"), std::string::npos);
  for (const char* file : {"/console.js", "/console.css", "/favicon.svg"}) {
    auto r = c.request("GET", file);  // keep-alive: the same connection
    ASSERT_TRUE(r) << file;
    EXPECT_EQ(r->status, 200) << file;
  }
  // The token file: created on first start, for the daemon's user only.
  struct stat st{};
  ASSERT_EQ(::stat((dir_.path() / "web-token").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
}

// The page and lscalctl share one path through the daemon: the same refusal, word for word, then
// the same session and pose.
TEST_F(WebConsoleTest, RequestsGoThroughTheSameStateMachineAsTheControlSocket) {
  start();
  HttpConnection c = connect();
  const auto op = log_in(c);
  auto refused = c.request("POST", "/api/capture", op, "{}");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 409);
  const auto socket_refusal = reply_of(run(ctl(socket()) + "capture"));
  EXPECT_EQ(refused->json()["error"], socket_refusal["error"]) << refused->body << "\n" << socket_refusal.dump();

  auto started = c.request("POST", "/api/new-session", op, R"({"name": "web1"})");
  ASSERT_TRUE(started);
  ASSERT_EQ(started->status, 200) << started->body;
  EXPECT_EQ(status()["session"], "web1");
  auto pose = c.request("POST", "/api/capture", op, R"({"wait": true})", std::chrono::seconds(120));
  ASSERT_TRUE(pose) << pose.error().message;
  ASSERT_EQ(pose->status, 200) << pose->body;
  EXPECT_EQ(pose->json()["result"]["quality"]["pose"], "p1");
  EXPECT_TRUE(pose->json()["result"]["quality"]["accepted"].get<bool>()) << pose->body;
  EXPECT_EQ(status()["last_pose"]["pose"], "p1");

  // The view of it, as the page draws it: markers, the pattern, the cut, the profile and edges.
  auto view = c.request("GET", "/api/view");
  ASSERT_TRUE(view);
  ASSERT_EQ(view->status, 200) << view->body.substr(0, 300);
  const auto v = view->json()["result"];
  EXPECT_EQ(v["pose"], "p1");
  EXPECT_EQ(v["frame"]["markers"].size(), 6u);
  EXPECT_EQ(v["frame"]["cut"]["points"].size(), 6u);
  EXPECT_EQ(v["frame"]["triangles"].size(), 3u);
  EXPECT_GT(v["frame"]["image"]["jpeg_base64"].get<std::string>().size(), 1000u);
  EXPECT_EQ(v["line"]["edges"].size(), 6u);
  EXPECT_EQ(v["line"]["profile"].size(), 2048u);
  EXPECT_GT(v["line"]["noise_dn"].get<double>(), 0.0);
  // The control socket's view is the same.
  const auto socket_view = reply_of(run(ctl(socket()) + "view"));
  EXPECT_EQ(socket_view["result"]["frame"]["cut"], v["frame"]["cut"]);
}

TEST_F(WebConsoleTest, WithoutTheTokenOrWithAWrongCsrfTokenNothingRuns) {
  start();
  ASSERT_TRUE(reply_of(run(ctl(socket()) + "new-session s1"))["ok"].get<bool>());
  HttpConnection c = connect();
  auto anonymous = c.request("POST", "/api/capture", {"Content-Type: application/json"}, "{}");
  ASSERT_TRUE(anonymous);
  EXPECT_EQ(anonymous->status, 401) << anonymous->body;
  auto wrong_token = c.request("POST", "/api/login", {"Content-Type: application/json"}, R"({"token": "0123456789abcdef"})");
  ASSERT_TRUE(wrong_token);
  EXPECT_EQ(wrong_token->status, 401);
  EXPECT_TRUE(wrong_token->header("set-cookie").empty());

  auto op = log_in(c);
  op[2] = "X-CSRF-Token: " + std::string(64, '0');
  auto wrong_csrf = c.request("POST", "/api/capture", op, "{}");
  ASSERT_TRUE(wrong_csrf);
  EXPECT_EQ(wrong_csrf->status, 403) << wrong_csrf->body;
  op.pop_back();
  auto no_csrf = c.request("POST", "/api/new-session", op, R"({"name": "s2"})");
  ASSERT_TRUE(no_csrf);
  EXPECT_EQ(no_csrf->status, 403);
  auto shutdown = c.request("POST", "/api/shutdown", log_in(c), "{}");
  ASSERT_TRUE(shutdown);
  EXPECT_EQ(shutdown->status, 403);

  const auto s = status();
  EXPECT_EQ(s["state"], "Armed");
  EXPECT_EQ(s["session"], "s1");
  EXPECT_FALSE(s.contains("last_pose")) << "a refused capture ran";
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "sessions" / "s2"));
}

TEST_F(WebConsoleTest, RequestRateSizeAndClientsAreLimited) {
  start([](YAML::Node& root) {
    root["web"]["max_requests_per_s"] = 5;
    root["web"]["max_clients"] = 4;
    root["web"]["max_request_bytes"] = 1024;
  });
  // 20 requests in one write at 5/s: one second's burst is served, the rest get 429 and do not run.
  HttpConnection c = connect();
  std::string burst;
  for (int i = 0; i < 20; ++i) burst += "GET /api/status HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  ASSERT_TRUE(c.send_raw(burst));
  int ok = 0, limited = 0;
  for (int i = 0; i < 20; ++i) {
    auto r = c.read_reply();
    ASSERT_TRUE(r) << i << ": " << r.error().message;
    if (r->status == 200) ++ok;
    if (r->status == 429) {
      ++limited;
      EXPECT_EQ(r->header("retry-after"), "1");
    }
  }
  EXPECT_GE(ok, 5);
  EXPECT_LE(ok, 6);
  EXPECT_EQ(ok + limited, 20);
  HttpConnection other = connect();
  auto served = other.request("GET", "/api/status");
  ASSERT_TRUE(served);
  EXPECT_EQ(served->status, 200) << "another connection is not limited by this one";

  HttpConnection big = connect();
  auto too_big = big.request("POST", "/api/login", {"Content-Type: application/json"}, std::string(2000, ' '));
  ASSERT_TRUE(too_big);
  EXPECT_EQ(too_big->status, 413);
  EXPECT_TRUE(big.wait_closed(std::chrono::seconds(10)));
  HttpConnection long_header = connect();
  auto too_long = long_header.request("GET", "/", {"X-Pad: " + std::string(9000, 'x')});
  ASSERT_TRUE(too_long);
  EXPECT_EQ(too_long->status, 431);

  // max_clients 4: `c`, `other` and the new ones; the fifth is refused with 503.
  std::vector<HttpConnection> more;
  for (int i = 0; i < 2; ++i) more.push_back(connect());
  HttpConnection fifth = connect();
  auto busy = fifth.read_reply(std::chrono::seconds(10));
  ASSERT_TRUE(busy) << busy.error().message;
  EXPECT_EQ(busy->status, 503);
}

TEST_F(WebConsoleTest, NoRequestReadsOutsideThePagesFilesAndTheSessionReports) {
  start();
  // A file the daemon may read, beside the session root: the rig file.
  ASSERT_TRUE(std::filesystem::exists(dir_.path() / "rig.yaml"));
  std::filesystem::create_directories(dir_.path() / "sessions");
  std::filesystem::create_directory_symlink(dir_.path(), dir_.path() / "sessions" / "link");
  const char* targets[] = {"/../rig.yaml", "/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/sessions/../rig.yaml",
                           "/sessions/..%2frig.yaml/report.html", "/sessions/link/report.html", "/sessions/link/rig.yaml",
                           "/console.js/..%2f..%2frig.yaml", "/etc/passwd", "/lscald.yaml", "/web-token"};
  HttpConnection c = connect();
  for (const char* t : targets) {
    SCOPED_TRACE(t);
    auto r = c.request("GET", t);
    if (!r) {  // a connection the console closed after a malformed request
      c = connect();
      continue;
    }
    EXPECT_TRUE(r->status == 400 || r->status == 404) << r->status << " " << r->body;
    EXPECT_EQ(r->body.find("line_camera"), std::string::npos);
    EXPECT_EQ(r->body.find(token_), std::string::npos);
    EXPECT_EQ(r->body.find("root:"), std::string::npos);
  }
}

TEST_F(WebConsoleTest, TheEventStreamCarriesTheStatusThenEveryEvent) {
  start();
  HttpConnection stream = connect();
  ASSERT_TRUE(stream.send_raw("GET /api/watch HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  auto head = stream.read_stream_head(std::chrono::seconds(10));
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
  EXPECT_NE(head->body.find("text/event-stream"), std::string::npos) << head->body;
  auto first = stream.next_event(std::chrono::seconds(10));
  ASSERT_TRUE(first);
  EXPECT_EQ((*first)["event"], "status");
  EXPECT_EQ((*first)["data"]["state"], "Idle");
  ASSERT_TRUE(reply_of(run(ctl(socket()) + "new-session ev"))["ok"].get<bool>());
  std::vector<std::string> names;
  for (int i = 0; i < 2; ++i) {
    auto e = stream.next_event(std::chrono::seconds(10));
    ASSERT_TRUE(e) << e.error().message;
    names.push_back((*e)["event"]);
    EXPECT_GT((*e)["published_ms"].get<int64_t>(), 0);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"state", "session"}));
}

// The page's Scan button (issue 14) sends `scan` as lscalctl does: enabled only in Armed (the
// command table it reads says so), refused elsewhere word for word as on the control socket; in
// Armed the page sees the state go to Scanning, the scan's start and its record, and the scan's
// usability advice (here: no line-scan calibration in the rig file yet, so "calibrate the static
// poses first").
TEST_F(WebConsoleTest, TheScanButtonScansOnlyWhenArmedAndShowsScanningAndTheAdvice) {
  start([](YAML::Node& root) { root["scan"]["lines"] = 200; });  // the conveyor renders 200 lines, not 600
  HttpConnection c = connect();
  auto page = c.request("GET", "/");
  ASSERT_TRUE(page);
  EXPECT_NE(page->body.find("<button id=\"scan\">Scan</button>"), std::string::npos);
  auto script = c.request("GET", "/console.js");
  ASSERT_TRUE(script);
  EXPECT_NE(script->body.find("operate('scan'"), std::string::npos) << "the Scan button sends no scan";
  auto commands = c.request("GET", "/api/commands");
  ASSERT_TRUE(commands);
  nlohmann::json allowed;
  const nlohmann::json table = commands->json();
  for (const auto& cmd : table["result"])
    if (cmd["name"] == "scan") allowed = cmd["allowed_in"];
  EXPECT_EQ(allowed, nlohmann::json::array({"Armed"})) << commands->body;

  const auto op = log_in(c);
  auto refused = c.request("POST", "/api/scan", op, "{}");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 409);
  const auto socket_refusal = reply_of(run(ctl(socket()) + "scan"));
  EXPECT_EQ(refused->json()["error"], socket_refusal["error"]) << refused->body << "\n" << socket_refusal.dump();

  HttpConnection stream = connect();
  ASSERT_TRUE(stream.send_raw("GET /api/watch HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  ASSERT_TRUE(stream.read_stream_head(std::chrono::seconds(10)));
  auto started = c.request("POST", "/api/new-session", op, R"({"name": "webscan"})");
  ASSERT_TRUE(started && started->status == 200) << (started ? started->body : started.error().message);
  auto scan = c.request("POST", "/api/scan", op, R"({"wait": false})");
  ASSERT_TRUE(scan);
  ASSERT_EQ(scan->status, 200) << scan->body;
  EXPECT_EQ(scan->json()["result"]["scan"], "s001");
  bool scanning = false, announced = false;
  nlohmann::json recorded;
  for (int i = 0; i < 100 && recorded.is_null(); ++i) {
    auto e = stream.next_event(std::chrono::seconds(60));
    ASSERT_TRUE(e) << e.error().message;
    const std::string event = (*e)["event"];
    if (event == "state" && (*e)["data"]["state"] == "Scanning") scanning = true;
    if (event == "scan_started") announced = (*e)["data"]["lines"] == 200;
    if (event == "scan") recorded = (*e)["data"];
  }
  EXPECT_TRUE(scanning);
  EXPECT_TRUE(announced);
  ASSERT_FALSE(recorded.is_null());
  EXPECT_EQ(recorded["status"], "complete") << recorded.dump();
  EXPECT_EQ(recorded["lines"], 200);
  EXPECT_FALSE(recorded["usable"].get<bool>());
  EXPECT_NE(recorded["motion"]["advice"].get<std::string>().find("calibrate the static poses first"), std::string::npos) << recorded.dump();
  // The page's status (what it shows after a reload) has the scan too, and the daemon is Armed again.
  auto now = c.request("GET", "/api/status");
  ASSERT_TRUE(now);
  EXPECT_EQ(now->json()["result"]["last_scan"]["motion"]["advice"], recorded["motion"]["advice"]);
  EXPECT_EQ(now->json()["result"]["state"], "Armed");
}

// 20 pages open while the operator captures: each gets every event and the view of each pose as
// it is announced, and the captures succeed. (What they cost the capture latency is measured by
// bench/web_console_bench.cc, not asserted here: this machine's speed is not the console's.)
TEST_F(WebConsoleTest, TwentyReadOnlyClientsGetEveryPoseWhileTheOperatorCaptures) {
  start();
  constexpr int kClients = 20, kPoses = 2;
  std::atomic<bool> stop{false};
  lscal::testing::PageClientCounts counts;
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i)
    clients.emplace_back(lscal::testing::run_page_client, lscal::testing::port_of(url_), std::cref(stop), std::ref(counts));
  for (int i = 0; i < 3000 && counts.streams < kClients && counts.failures == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(counts.streams, kClients);
  ASSERT_TRUE(reply_of(run(ctl(socket()) + "new-session many"))["ok"].get<bool>());
  for (int p = 1; p <= kPoses; ++p) {
    const auto r = reply_of(run(ctl(socket()) + "capture"));
    ASSERT_TRUE(r.value("ok", false)) << r.dump();
    // Every page has fetched this pose's view before the next capture (however slow the machine).
    for (int i = 0; i < 6000 && counts.views + counts.failures < kClients * p; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stop = true;
  for (auto& t : clients) t.join();
  EXPECT_EQ(counts.failures, 0);
  EXPECT_EQ(counts.poses, kClients * kPoses);
  EXPECT_EQ(counts.views, kClients * kPoses);
}

TEST(WebConsoleConfig, AWorldReadableTokenFileStopsTheDaemon) {
  ScratchDir dir("web-token");
  const auto token = dir.path() / "web-token";
  std::ofstream(token) << std::string(64, 'c') << "\n";
  ::chmod(token.c_str(), 0644);
  const auto config = write_simulated_config(dir.path(), [&](YAML::Node& root) {
    root["web"]["enabled"] = true;
    root["web"]["port"] = 0;
    root["web"]["token_file"] = token.string();
  });
  const auto r = run(std::string(LSCALD_PATH) + " --config " + config.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("web.token_file"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("chmod 600"), std::string::npos) << r.output;
}

// systemd's socket activation (lscald-web.socket): the daemon serves on the socket it is given,
// so the unit keeps PrivateNetwork=yes. systemd-socket-activate plays systemd's part.
TEST(WebConsoleSocketActivation, ServesOnThePassedSocket) {
  if (std::system("command -v systemd-socket-activate >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "systemd-socket-activate is not installed (Debian package systemd)";
  ScratchDir dir("web-activate");
  const auto config = write_simulated_config(dir.path(), [&](YAML::Node& root) {
    root["web"]["enabled"] = true;
    root["web"]["port"] = 1;  // not what it listens on: the passed socket wins
    root["web"]["token_file"] = (dir.path() / "web-token").string();
  });
  constexpr int kPort = 18431;
  const pid_t pid = ::fork();
  if (pid == 0) {
    (void)std::freopen((dir.path() / "lscald.log").c_str(), "w", stderr);
    // It listens, and on the first connection execs lscald with the socket (LISTEN_FDS, "web").
    ::execlp("systemd-socket-activate", "systemd-socket-activate", "--fdname=web", "-l",
             ("127.0.0.1:" + std::to_string(kPort)).c_str(), LSCALD_PATH, "--config", config.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::optional<HttpConnection> c;
  for (int i = 0; i < 500 && !c; ++i) {
    if (auto made = HttpConnection::connect("127.0.0.1", kPort)) c.emplace(std::move(*made));
    else std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(c) << "systemd-socket-activate does not listen";
  auto r = c->request("GET", "/api/status", {}, "", std::chrono::seconds(120));
  ASSERT_TRUE(r) << r.error().message << "\n" << testing::read_text(dir.path() / "lscald.log");
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->json()["result"]["web"]["url"], "http://127.0.0.1:" + std::to_string(kPort) + "/") << r->body;
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
}

}  // namespace
}  // namespace lscal::daemon
