#pragma once
// One small command-line parser for the package's tools (src/tools/): options are declared with
// their target, a metavariable and a help line; parse() fills the targets and throws a
// CommandLineError naming the option and the value on anything it cannot take; --help prints the
// generated usage. Options are "--name VALUE" or "--name=VALUE"; flags take no value.

#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace auv_docking {

/** A bad command line. what() names the option and the value, e.g.
 *  "--timeout: expected a number > 0, got 'abc'". */
class CommandLineError : public std::runtime_error {
 public:
  explicit CommandLineError(const std::string& what) : std::runtime_error(what) {}
};

class CommandLine {
 public:
  /** `program` prefixes error messages; `summary` is the first help line after "usage:";
   *  `description` (may be empty) follows the option list in --help. */
  CommandLine(std::string program, std::string summary, std::string description = "");

  /** --name (no value): sets *target to true. */
  CommandLine& flag(const std::string& name, bool* target, const std::string& help);
  /** --name VALUE: any non-empty text, or one of `choices` if given. */
  CommandLine& text(const std::string& name, std::string* target, const std::string& metavar,
                    const std::string& help, std::vector<std::string> choices = {});
  /** --name true|false. */
  CommandLine& boolean(const std::string& name, bool* target, const std::string& help);
  /** --name X: a finite number, >= min (> min if min_exclusive). */
  CommandLine& number(const std::string& name, double* target, const std::string& metavar,
                      const std::string& help, double min = -std::numeric_limits<double>::infinity(),
                      bool min_exclusive = false);
  /** --name N: a whole number >= min. */
  CommandLine& integer(const std::string& name, long* target, const std::string& metavar,
                       const std::string& help, long min = std::numeric_limits<long>::min());
  CommandLine& integer(const std::string& name, int* target, const std::string& metavar,
                       const std::string& help, int min = std::numeric_limits<int>::min());
  /** --name VALUE handed to `parse`, which throws CommandLineError with the reason (e.g.
   *  "expected FIRST:LAST[:STRIDE]"); the option name and the value are added to the message. */
  CommandLine& custom(const std::string& name, const std::string& metavar, const std::string& help,
                      std::function<void(const std::string&)> parse);
  /** The option must be given (checked at the end of parse()). */
  CommandLine& required(const std::string& name);

  /** Parses argv[1..argc-1]. Throws CommandLineError; sets helpRequested() on -h/--help (and
   *  then stops parsing). */
  void parse(int argc, const char* const* argv);
  /** parse(); on --help prints help() to stdout and exits 0; on an error prints
   *  "PROGRAM: message" and a pointer to --help to stderr and exits 2. */
  void parseOrExit(int argc, const char* const* argv);

  bool given(const std::string& name) const;
  bool helpRequested() const { return help_requested_; }
  std::string help() const;
  const std::string& program() const { return program_; }

 private:
  struct Option {
    std::string name, metavar, help;
    bool takes_value = true;
    bool required = false;
    bool given = false;
    std::function<void(const std::string&)> set;
  };
  Option& add(const std::string& name);
  Option* find(const std::string& name);
  const Option* find(const std::string& name) const;

  std::string program_, summary_, description_;
  std::vector<Option> options_;
  bool help_requested_ = false;
};

}  // namespace auv_docking
