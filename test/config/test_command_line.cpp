// CommandLine (the tools' option parser): values land in their targets, and every rejected
// command line names the option and the value.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "auv_docking/config/command_line.h"

namespace auv_docking {
namespace {

struct Parsed {
  std::string profile = "static";
  double timeout = 20.0;
  long runs = 200;
  int workers = 2;
  bool replay = false;
  bool soft = true;
  long first = 0, last = 0;
};

CommandLine lineFor(Parsed* p) {
  CommandLine cl("tool", "--profile NAME [options]", "A test tool.");
  cl.text("--profile", &p->profile, "NAME", "profile", {"static", "vertical"})
      .number("--timeout", &p->timeout, "S", "simulated timeout", 0.0, true)
      .integer("--runs", &p->runs, "N", "runs per profile", 1)
      .integer("--workers", &p->workers, "N", "worker processes", 1)
      .flag("--replay", &p->replay, "replay one run")
      .boolean("--soft", &p->soft, "soft constraints")
      .custom("--seeds", "FIRST:LAST", "seed range", [p](const std::string& v) {
        const std::size_t c = v.find(':');
        if (c == std::string::npos) throw CommandLineError("expected FIRST:LAST");
        p->first = std::stol(v.substr(0, c));
        p->last = std::stol(v.substr(c + 1));
      });
  return cl;
}

/** The CommandLineError message for the arguments, or a failure if they parse. */
std::string errorFor(std::vector<const char*> args) {
  Parsed p;
  CommandLine cl = lineFor(&p);
  args.insert(args.begin(), "tool");
  try {
    cl.parse(static_cast<int>(args.size()), args.data());
  } catch (const CommandLineError& e) {
    return e.what();
  }
  ADD_FAILURE() << "parsed without an error";
  return "";
}

TEST(CommandLine, FillsEveryKindOfTarget) {
  Parsed p;
  CommandLine cl = lineFor(&p);
  const char* argv[] = {"tool", "--profile", "vertical", "--timeout=3.5", "--runs", "12", "--replay",
                        "--soft", "false", "--seeds", "4:9", "--workers", "3"};
  cl.parse(13, argv);
  EXPECT_EQ(p.profile, "vertical");
  EXPECT_DOUBLE_EQ(p.timeout, 3.5);
  EXPECT_EQ(p.runs, 12);
  EXPECT_EQ(p.workers, 3);
  EXPECT_TRUE(p.replay);
  EXPECT_FALSE(p.soft);
  EXPECT_EQ(p.first, 4);
  EXPECT_EQ(p.last, 9);
  EXPECT_TRUE(cl.given("--timeout"));
  EXPECT_FALSE(cl.helpRequested());
}

TEST(CommandLine, DefaultsStayWhenNotGiven) {
  Parsed p;
  CommandLine cl = lineFor(&p);
  const char* argv[] = {"tool"};
  cl.parse(1, argv);
  EXPECT_EQ(p.profile, "static");
  EXPECT_DOUBLE_EQ(p.timeout, 20.0);
  EXPECT_FALSE(cl.given("--timeout"));
}

TEST(CommandLine, ErrorsNameTheOptionAndTheValue) {
  EXPECT_EQ(errorFor({"--timeout", "abc"}), "--timeout: expected a number > 0, got 'abc'");
  EXPECT_EQ(errorFor({"--timeout", "0"}), "--timeout: expected a number > 0, got '0'");
  EXPECT_EQ(errorFor({"--timeout", "nan"}), "--timeout: expected a number > 0, got 'nan'");
  EXPECT_EQ(errorFor({"--runs", "0"}), "--runs: expected a whole number >= 1, got '0'");
  EXPECT_EQ(errorFor({"--runs", "2.5"}), "--runs: expected a whole number >= 1, got '2.5'");
  EXPECT_EQ(errorFor({"--workers", "99999999999"}),
            "--workers: expected a whole number >= 1, got '99999999999'");
  EXPECT_EQ(errorFor({"--profile", "lateral"}),
            "--profile: expected one of static, vertical, got 'lateral'");
  EXPECT_EQ(errorFor({"--soft", "yes"}), "--soft: expected true or false, got 'yes'");
  EXPECT_EQ(errorFor({"--seeds", "7"}), "--seeds: expected FIRST:LAST, got '7'");
  EXPECT_EQ(errorFor({"--replay=1"}), "--replay: takes no value, got '1'");
}

TEST(CommandLine, RejectsUnknownMissingAndStrayArguments) {
  EXPECT_EQ(errorFor({"--tiemout", "3"}), "unknown option '--tiemout'");
  EXPECT_EQ(errorFor({"--timeout"}), "--timeout: needs a value (S)");
  EXPECT_EQ(errorFor({"static"}), "unexpected argument 'static' (options start with --)");
}

TEST(CommandLine, RequiredOptionMustBeGiven) {
  Parsed p;
  CommandLine cl = lineFor(&p);
  cl.required("--profile");
  const char* argv[] = {"tool", "--runs", "3"};
  try {
    cl.parse(3, argv);
    ADD_FAILURE() << "parsed without --profile";
  } catch (const CommandLineError& e) {
    EXPECT_EQ(std::string(e.what()), "--profile is required");
  }
}

TEST(CommandLine, HelpListsEveryOption) {
  Parsed p;
  CommandLine cl = lineFor(&p);
  const char* argv[] = {"tool", "--runs", "3", "--help", "--bogus"};
  cl.parse(5, argv);  // stops at --help: the unknown option after it is not an error
  EXPECT_TRUE(cl.helpRequested());
  const std::string h = cl.help();
  EXPECT_EQ(h.rfind("usage: tool --profile NAME [options]\n", 0), 0u) << h;
  for (const char* o : {"--profile static|vertical", "--timeout S", "--runs N", "--replay",
                        "--soft true|false", "--seeds FIRST:LAST", "-h, --help", "A test tool."}) {
    EXPECT_NE(h.find(o), std::string::npos) << o << " missing from:\n" << h;
  }
}

}  // namespace
}  // namespace auv_docking
