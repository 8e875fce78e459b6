// Request validation of the control protocol: every malformed request gets an error object
// naming what is wrong.
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lscal/daemon/protocol.h"

namespace lscal::daemon {
namespace {

struct BadCase {
  const char* line;
  const char* code;
  const char* message_contains;
};

TEST(ControlProtocol, MalformedRequestsAreAnsweredWithErrors) {
  const BadCase cases[] = {
      {"not json", kCodeBadRequest, "not valid JSON"},
      {"[1,2]", kCodeBadRequest, "JSON object"},
      {"{}", kCodeBadRequest, "missing \"cmd\""},
      {R"({"cmd": 3})", kCodeBadRequest, "\"cmd\" must be a string"},
      {R"({"cmd": "fly"})", kCodeUnknownCommand, "unknown command 'fly'"},
      {R"({"cmd": "new-session"})", kCodeBadRequest, "missing \"name\""},
      {R"({"cmd": "new-session", "name": 5})", kCodeBadRequest, "\"name\" must be a string"},
      {R"({"cmd": "new-session", "name": "../etc"})", kCodeBadRequest, "path separators"},
      {R"({"cmd": "new-session", "name": "a/b"})", kCodeBadRequest, "path separators"},
      {R"({"cmd": "new-session", "name": ".hidden"})", kCodeBadRequest, "start with '.'"},
      {R"({"cmd": "new-session", "name": ""})", kCodeBadRequest, "1..64"},
      {R"({"cmd": "new-session", "name": "sp ace"})", kCodeBadRequest, "only [A-Za-z0-9_.-]"},
      {R"({"cmd": "replay"})", kCodeBadRequest, "missing \"session\""},
      {R"({"cmd": "replay", "session": "x\\y"})", kCodeBadRequest, "path separators"},
      {R"({"cmd": "capture", "wait": "yes"})", kCodeBadRequest, "\"wait\" must be true or false"},
      {R"({"cmd": "new-session", "name": "s", "resume": 1})", kCodeBadRequest, "\"resume\" must be true or false"},
      {R"({"cmd": "new-session", "name": "s", "verify": "yes"})", kCodeBadRequest, "\"verify\" must be true or false"},
      {R"({"cmd": "verify", "name": "s"})", kCodeBadRequest, "unexpected argument \"name\""},
      {R"({"cmd": "capture", "resume": true})", kCodeBadRequest, "unexpected argument \"resume\""},
      {R"({"cmd": "new-session", "name": "/etc"})", kCodeBadRequest, "path separators"},
      {R"({"cmd": "new-session", "name": ".."})", kCodeBadRequest, "start with '.'"},
      {R"({"cmd": "result", "session": "../other"})", kCodeBadRequest, "path separators"},
      {R"({"cmd": "replay", "session": "/var/lib/x"})", kCodeBadRequest, "path separators"},
      {R"({"cmd": "status", "verbose": true})", kCodeBadRequest, "unexpected argument \"verbose\""},
      {R"({"cmd": "status", "id": [1]})", kCodeBadRequest, "\"id\" must be"},
      {R"({"cmd": "scan", "lines": "600"})", kCodeBadRequest, "\"lines\" must be a positive integer"},
      {R"({"cmd": "scan", "lines": 0})", kCodeBadRequest, "\"lines\" must be a positive integer"},
      {R"({"cmd": "capture", "lines": 600})", kCodeBadRequest, "unexpected argument \"lines\""},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.line);
    ParsedRequest p = parse_request(c.line);
    ASSERT_FALSE(p.request.has_value());
    ASSERT_TRUE(p.error.has_value());
    EXPECT_EQ(p.error->code, c.code);
    EXPECT_NE(p.error->message.find(c.message_contains), std::string::npos) << p.error->message;
  }
}

TEST(ControlProtocol, ErrorRepliesEchoTheRequestId) {
  ParsedRequest p = parse_request(R"({"id": 42, "cmd": "nope"})");
  ASSERT_TRUE(p.error);
  EXPECT_EQ(p.error->id, 42);
  const auto reply = nlohmann::json::parse(reply_error(p.error->id, p.error->code, p.error->message));
  EXPECT_EQ(reply["id"], 42);
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_EQ(reply["error"]["code"], kCodeUnknownCommand);
}

TEST(ControlProtocol, ValidRequestsParse) {
  ParsedRequest p = parse_request(R"({"id": "a", "cmd": "new-session", "name": "bench-1.2_x"})");
  ASSERT_TRUE(p.request) << p.error->message;
  EXPECT_EQ(p.request->operation, Operation::kNewSession);
  EXPECT_EQ(p.request->session, "bench-1.2_x");
  EXPECT_EQ(p.request->id, "a");

  p = parse_request(R"({"cmd": "new-session", "name": "s", "resume": true})");
  ASSERT_TRUE(p.request) << p.error->message;
  EXPECT_TRUE(p.request->resume);
  EXPECT_FALSE(p.request->wait);

  p = parse_request(R"({"cmd": "scan", "lines": 1200, "wait": true})");
  ASSERT_TRUE(p.request) << p.error->message;
  EXPECT_EQ(p.request->operation, Operation::kScan);
  EXPECT_EQ(p.request->lines, 1200);
  EXPECT_TRUE(p.request->wait);

  p = parse_request(R"({"cmd": "capture", "wait": true})");
  ASSERT_TRUE(p.request);
  EXPECT_EQ(p.request->operation, Operation::kCapture);
  EXPECT_TRUE(p.request->wait);
  EXPECT_TRUE(p.request->id.is_null());

  for (const char* cmd : {"status", "discard-last", "calibrate", "result", "watch", "shutdown"}) {
    p = parse_request(std::string(R"({"cmd": ")") + cmd + "\"}");
    ASSERT_TRUE(p.request) << cmd;
    EXPECT_EQ(to_string(p.request->operation), std::string(cmd));
  }
}

// The command table a client builds its buttons from says where each command is allowed, as the
// state table does (the web page enables a button only there).
TEST(ControlProtocol, TheCommandTableListsTheStatesEachCommandIsAllowedIn) {
  std::map<std::string, std::vector<std::string>> allowed;
  for (const auto& c : describe_commands()) allowed[c["name"]] = c["allowed_in"].get<std::vector<std::string>>();
  EXPECT_EQ(allowed["capture"], (std::vector<std::string>{"Armed"}));
  EXPECT_EQ(allowed["new-session"], (std::vector<std::string>{"Idle", "Armed", "Fault"}));
  EXPECT_EQ(allowed["replay"], (std::vector<std::string>{"Idle", "Armed"}));
  EXPECT_EQ(allowed["status"].size(), 7u);  // every state
  EXPECT_EQ(allowed["scan"], (std::vector<std::string>{"Armed"}));
}

TEST(ControlProtocol, EventsAndRepliesAreSingleLines) {
  const std::string e = event_line("pose", {{"text", "line\nbreak"}});
  EXPECT_EQ(e.find('\n'), e.size() - 1);
  const std::string r = reply_ok(1, {{"bytes", std::string("\xff\xfe")}});  // invalid UTF-8 replaced, not thrown
  EXPECT_EQ(r.find('\n'), r.size() - 1);
}

}  // namespace
}  // namespace lscal::daemon
