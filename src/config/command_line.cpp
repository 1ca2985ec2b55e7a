#include "auv_docking/config/command_line.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <utility>

namespace auv_docking {

namespace {

std::string joined(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

std::string numberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/** The reason for a rejected value; CommandLine::parse adds the option and the value. */
struct BadValue {
  std::string expected;
};

}  // namespace

CommandLine::CommandLine(std::string program, std::string summary, std::string description)
    : program_(std::move(program)), summary_(std::move(summary)), description_(std::move(description)) {}

CommandLine::Option& CommandLine::add(const std::string& name) {
  if (name.size() < 3 || name.compare(0, 2, "--") != 0) {
    throw std::logic_error("CommandLine: option names start with --, got '" + name + "'");
  }
  if (find(name) || name == "--help") {
    throw std::logic_error("CommandLine: option " + name + " declared twice");
  }
  options_.push_back(Option{});
  options_.back().name = name;
  return options_.back();
}

CommandLine::Option* CommandLine::find(const std::string& name) {
  for (Option& o : options_) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

const CommandLine::Option* CommandLine::find(const std::string& name) const {
  for (const Option& o : options_) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

CommandLine& CommandLine::flag(const std::string& name, bool* target, const std::string& help) {
  Option& o = add(name);
  o.takes_value = false;
  o.help = help;
  o.set = [target](const std::string&) { *target = true; };
  return *this;
}

CommandLine& CommandLine::text(const std::string& name, std::string* target, const std::string& metavar,
                               const std::string& help, std::vector<std::string> choices) {
  Option& o = add(name);
  o.metavar = choices.empty() ? metavar : joined(choices, "|");
  o.help = help;
  o.set = [target, choices](const std::string& v) {
    if (!choices.empty()) {
      for (const std::string& c : choices) {
        if (v == c) {
          *target = v;
          return;
        }
      }
      throw BadValue{"expected one of " + joined(choices, ", ")};
    }
    if (v.empty()) throw BadValue{"expected a non-empty value"};
    *target = v;
  };
  return *this;
}

CommandLine& CommandLine::boolean(const std::string& name, bool* target, const std::string& help) {
  Option& o = add(name);
  o.metavar = "true|false";
  o.help = help;
  o.set = [target](const std::string& v) {
    if (v == "true") *target = true;
    else if (v == "false") *target = false;
    else throw BadValue{"expected true or false"};
  };
  return *this;
}

CommandLine& CommandLine::number(const std::string& name, double* target, const std::string& metavar,
                                 const std::string& help, double min, bool min_exclusive) {
  Option& o = add(name);
  o.metavar = metavar;
  o.help = help;
  o.set = [target, min, min_exclusive](const std::string& v) {
    std::string expected = "a number";
    if (std::isfinite(min)) expected += (min_exclusive ? " > " : " >= ") + numberText(min);
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(x) ||
        (min_exclusive ? x <= min : x < min)) {
      throw BadValue{"expected " + expected};
    }
    *target = x;
  };
  return *this;
}

namespace {

/** The setter of a whole-number option of type T (int or long): a whole number >= min that fits
 *  in T. */
template <typename T>
std::function<void(const std::string&)> wholeNumberSetter(T* target, T min) {
  return [target, min](const std::string& v) {
    const std::string expected =
        "expected a whole number" +
        (min == std::numeric_limits<T>::min() ? std::string() : " >= " + std::to_string(min));
    char* end = nullptr;
    errno = 0;
    const long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || errno == ERANGE || x < min || x > std::numeric_limits<T>::max()) {
      throw BadValue{expected};
    }
    *target = static_cast<T>(x);
  };
}

}  // namespace

CommandLine& CommandLine::integer(const std::string& name, long* target, const std::string& metavar,
                                  const std::string& help, long min) {
  Option& o = add(name);
  o.metavar = metavar;
  o.help = help;
  o.set = wholeNumberSetter(target, min);
  return *this;
}

CommandLine& CommandLine::integer(const std::string& name, int* target, const std::string& metavar,
                                  const std::string& help, int min) {
  Option& o = add(name);
  o.metavar = metavar;
  o.help = help;
  o.set = wholeNumberSetter(target, min);
  return *this;
}

CommandLine& CommandLine::custom(const std::string& name, const std::string& metavar,
                                 const std::string& help, std::function<void(const std::string&)> parse) {
  Option& o = add(name);
  o.metavar = metavar;
  o.help = help;
  o.set = [parse](const std::string& v) {
    try {
      parse(v);
    } catch (const CommandLineError& e) {
      throw BadValue{e.what()};
    }
  };
  return *this;
}

CommandLine& CommandLine::required(const std::string& name) {
  Option* o = find(name);
  if (!o) throw std::logic_error("CommandLine: required(" + name + "): no such option");
  o->required = true;
  return *this;
}

void CommandLine::parse(int argc, const char* const* argv) {
  help_requested_ = false;
  for (Option& o : options_) o.given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      help_requested_ = true;
      return;
    }
    if (arg.compare(0, 2, "--") != 0) {
      throw CommandLineError("unexpected argument '" + arg + "' (options start with --)");
    }
    const std::size_t eq = arg.find('=');
    const std::string name = arg.substr(0, eq);
    Option* o = find(name);
    if (!o) throw CommandLineError("unknown option '" + name + "'");
    std::string value;
    if (!o->takes_value) {
      if (eq != std::string::npos) throw CommandLineError(name + ": takes no value, got '" + arg.substr(eq + 1) + "'");
    } else if (eq != std::string::npos) {
      value = arg.substr(eq + 1);
    } else if (i + 1 < argc) {
      value = argv[++i];
    } else {
      throw CommandLineError(name + ": needs a value (" + o->metavar + ")");
    }
    try {
      o->set(value);
    } catch (const BadValue& b) {
      throw CommandLineError(name + ": " + b.expected + ", got '" + value + "'");
    }
    o->given = true;
  }
  for (const Option& o : options_) {
    if (o.required && !o.given) throw CommandLineError(o.name + " is required");
  }
}

void CommandLine::parseOrExit(int argc, const char* const* argv) {
  try {
    parse(argc, argv);
  } catch (const CommandLineError& e) {
    std::fprintf(stderr, "%s: %s\n(%s --help lists the options)\n", program_.c_str(), e.what(),
                 program_.c_str());
    std::exit(2);
  }
  if (help_requested_) {
    std::fputs(help().c_str(), stdout);
    std::exit(0);
  }
}

bool CommandLine::given(const std::string& name) const {
  const Option* o = find(name);
  return o && o->given;
}

std::string CommandLine::help() const {
  std::ostringstream s;
  s << "usage: " << program_ << " " << summary_ << "\n\noptions:\n";
  std::vector<std::string> heads;
  std::size_t width = std::string("-h, --help").size();
  for (const Option& o : options_) {
    heads.push_back(o.name + (o.takes_value ? " " + o.metavar : std::string()));
    width = std::max(width, heads.back().size());
  }
  for (size_t k = 0; k < options_.size(); ++k) {
    s << "  " << heads[k] << std::string(width + 2 - heads[k].size(), ' ') << options_[k].help
      << (options_[k].required ? " (required)" : "") << "\n";
  }
  s << "  -h, --help" << std::string(width + 2 - 10, ' ') << "this text\n";
  if (!description_.empty()) s << "\n" << description_ << "\n";
  return s.str();
}

}  // namespace auv_docking
