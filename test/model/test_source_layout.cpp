// The source layout (README.md#source-layout): each folder of the ROS-free core includes only the
// folders of the libraries below it, the include graph between the folders of src/ and
// include/auv_docking/ has no cycle, no header of mpc/ pulls in yaml-cpp, and the model stays a
// plain Eigen library. Everything is checked by folder, never by file name. And no function of
// src/ is longer than kMaxFunctionLines. Reads the package's own sources.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path& root() {
  static const fs::path r(AUV_DOCKING_SOURCE_DIR);
  return r;
}

struct Include {
  std::string file;  // relative to the package
  int line;
  std::string target;  // what is between the quotes or angle brackets
  bool angle;
};

/** Every #include of one file. */
std::vector<Include> includesOfFile(const fs::path& path) {
  static const std::regex re("^\\s*#\\s*include\\s*([<\"])([^>\"]+)[>\"]");
  std::vector<Include> out;
  std::ifstream in(path);
  std::string text;
  int n = 0;
  while (std::getline(in, text)) {
    ++n;
    std::smatch m;
    if (std::regex_search(text, m, re)) {
      out.push_back({fs::relative(path, root()).string(), n, m[2].str(), m[1].str() == "<"});
    }
  }
  return out;
}

bool isSource(const fs::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".h" || ext == ".cpp";
}

/** Every #include of the .h/.cpp files in src/<folder> and include/auv_docking/<folder>. */
std::vector<Include> includesOf(const std::string& folder) {
  std::vector<Include> out;
  for (const fs::path& dir : {root() / "src" / folder, root() / "include" / "auv_docking" / folder}) {
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (!isSource(entry.path())) continue;
      const std::vector<Include> file = includesOfFile(entry.path());
      out.insert(out.end(), file.begin(), file.end());
    }
  }
  return out;
}

/** Every folder of src/ and include/auv_docking/ (the core, the tools, ROS and RViz). */
std::set<std::string> allFolders() {
  std::set<std::string> out;
  for (const fs::path& dir : {root() / "src", root() / "include" / "auv_docking"}) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_directory()) out.insert(entry.path().filename().string());
    }
  }
  return out;
}

/** "mpc" for "auv_docking/mpc/x.h"; "" for anything else. */
std::string packageFolder(const std::string& target) {
  static const std::regex re("^auv_docking/([a-z_]+)/");
  std::smatch m;
  return std::regex_search(target, m, re) ? m[1].str() : "";
}

/** The folders of the package each core folder may include (the library graph of CMakeLists.txt,
 *  README.md#source-layout). */
const std::map<std::string, std::set<std::string>>& allowedFolders() {
  static const std::map<std::string, std::set<std::string>> allowed = {
      {"common", {"common"}},
      {"model", {"model", "common"}},
      {"config", {"config", "model", "common"}},
      {"estimation", {"estimation", "model", "common"}},
      {"kkt", {"kkt", "common"}},
      {"mpc", {"mpc", "kkt", "estimation", "model", "common"}},
      {"loaders", {"loaders", "mpc", "kkt", "estimation", "config", "model", "common"}},
      {"vision", {"vision", "estimation", "config", "model", "common"}},
      // mpc: the header-only adapter of MpcController to the closed loop (closed_loop_mpc.h), for
      // the tools that link the MPC; auv_docking_sim itself does not link it.
      {"sim", {"sim", "mpc", "kkt", "vision", "estimation", "config", "model", "common"}},
  };
  return allowed;
}

/** The longest a function body in src/ may be [lines between its braces]. */
constexpr int kMaxFunctionLines = 120;

/** The text with comments, string and character literals blanked (their line breaks kept), so
 *  that the braces left are the code's. */
std::string codeOnly(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  const std::size_t n = text.size();
  auto keepLines = [&](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to && k < n; ++k) {
      if (text[k] == '\n') out += '\n';
    }
  };
  std::size_t i = 0;
  while (i < n) {
    if (text.compare(i, 2, "//") == 0) {
      while (i < n && text[i] != '\n') ++i;
    } else if (text.compare(i, 2, "/*") == 0) {
      const std::size_t end = text.find("*/", i + 2);
      const std::size_t to = end == std::string::npos ? n : end + 2;
      keepLines(i, to);
      i = to;
    } else if (text.compare(i, 2, "R\"") == 0 && (i == 0 || !std::isalnum(static_cast<unsigned char>(text[i - 1])))) {
      const std::size_t open = text.find('(', i);
      const std::string close = ")" + text.substr(i + 2, open - i - 2) + "\"";
      const std::size_t end = text.find(close, open);
      const std::size_t to = end == std::string::npos ? n : end + close.size();
      out += "\"\"";
      keepLines(i, to);
      i = to;
    } else if (text[i] == '"' || (text[i] == '\'' && !(i > 0 && std::isxdigit(static_cast<unsigned char>(text[i - 1]))))) {
      // A literal (a quote after a hex digit is C++14's digit separator, 1'000).
      const char q = text[i];
      std::size_t j = i + 1;
      while (j < n && text[j] != q && text[j] != '\n') j += text[j] == '\\' ? 2 : 1;
      out += q;
      out += q;
      i = j + 1;
    } else {
      out += text[i++];
    }
  }
  return out;
}

struct FunctionBody {
  std::string name;
  int line;   // of the opening brace
  int lines;  // between the braces
};

/** The bodies of the functions defined at namespace or class scope (lambdas and blocks inside a
 *  function count as part of it): a brace-matching scan that reads what comes before each `{`
 *  since the last `;`, `{` or `}` — a namespace, class, struct, union or enum head opens a scope,
 *  a head ending in `)` (maybe followed by const, noexcept, override, a trailing return type or
 *  a constructor's initialisers) a function, anything else (an initialiser) a block. */
std::vector<FunctionBody> functionBodies(const std::string& source) {
  static const std::regex scope("\\b(namespace|class|struct|union|enum)\\b[^()]*$");
  static const std::regex function(
      "\\)\\s*(const|noexcept|override|final|mutable|\\s)*(->[^;{}]*)?$|\\)\\s*:[^;{}]*$");
  static const std::regex name("([~\\w:]+)\\s*\\(");
  const std::string code = codeOnly(source);
  enum Kind { kScope, kFunction, kBlock };
  struct Open {
    Kind kind;
    int line;
    std::string name;
    std::size_t head_begin;
  };
  std::vector<Open> stack;
  std::vector<FunctionBody> out;
  std::size_t head_begin = 0;
  int line = 1;
  for (std::size_t i = 0; i < code.size(); ++i) {
    const char c = code[i];
    if (c == '\n') {
      ++line;
    } else if (c == ';') {
      head_begin = i + 1;
    } else if (c == '{') {
      const std::size_t this_head = head_begin;
      std::string head = code.substr(head_begin, i - head_begin);
      head_begin = i + 1;
      // Trim the trailing white space the patterns anchor on.
      while (!head.empty() && std::isspace(static_cast<unsigned char>(head.back()))) head.pop_back();
      if (!stack.empty() && stack.back().kind != kScope) {
        stack.push_back({kBlock, line, "", this_head});
      } else if (std::regex_search(head, scope)) {
        stack.push_back({kScope, line, "", this_head});
      } else if (std::regex_search(head, function)) {
        std::smatch m;
        stack.push_back(
            {kFunction, line, std::regex_search(head, m, name) ? m[1].str() : head, this_head});
      } else {
        stack.push_back({kBlock, line, "", this_head});
      }
    } else if (c == '}') {
      head_begin = i + 1;
      if (stack.empty()) continue;
      const Open open = stack.back();
      stack.pop_back();
      if (open.kind != kFunction) continue;
      // A constructor's brace initialiser (": a_{1}, b_(2) {"): the head goes on to the body.
      std::size_t next = i + 1;
      while (next < code.size() && std::isspace(static_cast<unsigned char>(code[next]))) ++next;
      if (next < code.size() && (code[next] == ',' || code[next] == '{')) {
        head_begin = open.head_begin;
        continue;
      }
      out.push_back({open.name, open.line, line - open.line - 1});
    }
  }
  return out;
}

std::string where(const Include& inc) {
  return inc.file + ":" + std::to_string(inc.line) + " includes " + inc.target;
}

}  // namespace

TEST(SourceLayout, EveryCoreFolderHasSources) {
  // A folder renamed or emptied would make the checks below pass vacuously.
  for (const auto& [folder, allowed] : allowedFolders()) {
    EXPECT_FALSE(includesOf(folder).empty()) << folder;
  }
}

TEST(SourceLayout, CoreFoldersIncludeOnlyTheLibrariesBelowThem) {
  for (const auto& [folder, allowed] : allowedFolders()) {
    for (const Include& inc : includesOf(folder)) {
      if (inc.angle) continue;
      const std::string target = packageFolder(inc.target);
      if (target.empty()) continue;  // a local header of the folder
      EXPECT_TRUE(allowed.count(target)) << where(inc) << ": " << folder << " may include only "
                                         << "its own folder and the libraries below it";
    }
  }
}

TEST(SourceLayout, FoldersIncludeEachOtherWithoutCycles) {
  // The graph "folder A includes a header of folder B" over every folder of src/ and
  // include/auv_docking/, with one include as the witness of each edge.
  std::map<std::string, std::map<std::string, Include>> edges;
  for (const std::string& folder : allFolders()) {
    for (const Include& inc : includesOf(folder)) {
      const std::string target = packageFolder(inc.target);
      if (inc.angle || target.empty() || target == folder) continue;
      edges[folder].emplace(target, inc);
    }
  }
  ASSERT_FALSE(edges.empty());
  // Depth-first search; a folder met again while still on the path closes a cycle.
  std::map<std::string, int> state;  // 0 unvisited, 1 on the path, 2 done
  std::vector<std::string> path;
  std::function<void(const std::string&)> visit = [&](const std::string& folder) {
    state[folder] = 1;
    path.push_back(folder);
    for (const auto& [target, inc] : edges[folder]) {
      if (state[target] == 1) {
        std::string cycle;
        for (auto it = std::find(path.begin(), path.end(), target); it != path.end(); ++it) {
          const Include& step = edges[*it].at(it + 1 != path.end() ? *(it + 1) : target);
          cycle += "\n  " + where(step);
        }
        ADD_FAILURE() << "the folders include each other in a cycle:" << cycle;
      } else if (state[target] == 0) {
        visit(target);
      }
    }
    path.pop_back();
    state[folder] = 2;
  };
  for (const auto& [folder, targets] : edges) {
    if (state[folder] == 0) visit(folder);
  }
}

TEST(SourceLayout, NoMpcHeaderReachesYamlCpp) {
  // Every user of the MPC includes its headers: none of them may pull in yaml-cpp, directly or
  // through the package's headers they include.
  const fs::path headers = root() / "include";
  const fs::path mpc = headers / "auv_docking" / "mpc";
  ASSERT_TRUE(fs::is_directory(mpc));
  for (const auto& entry : fs::directory_iterator(mpc)) {
    if (!isSource(entry.path())) continue;
    std::set<std::string> seen;
    // The include chain from the mpc/ header to the file being read.
    std::function<void(const fs::path&, const std::string&)> reach =
        [&](const fs::path& file, const std::string& chain) {
          for (const Include& inc : includesOfFile(file)) {
            if (inc.angle && inc.target.rfind("yaml-cpp/", 0) == 0) {
              ADD_FAILURE() << chain << " -> " << inc.target << " (" << where(inc) << ")";
            }
            if (inc.angle || packageFolder(inc.target).empty()) continue;
            if (!seen.insert(inc.target).second) continue;
            const fs::path next = headers / inc.target;
            if (fs::exists(next)) reach(next, chain + " -> " + inc.target);
          }
        };
    reach(entry.path(), fs::relative(entry.path(), root()).string());
  }
}

TEST(SourceLayout, CoreHasNoRosIncludes) {
  static const std::regex ros("^(ros|tf2|tf2_ros|rviz|rosgraph_msgs|std_msgs|geometry_msgs|"
                              "nav_msgs|auv_docking/ros|auv_docking/rviz)/");
  for (const auto& [folder, allowed] : allowedFolders()) {
    for (const Include& inc : includesOf(folder)) {
      EXPECT_FALSE(std::regex_search(inc.target, ros)) << where(inc);
      EXPECT_NE(inc.target.rfind("auv_docking/msg", 0), 0u) << where(inc);
    }
  }
}

TEST(SourceLayout, ModelIncludesOnlyTheStandardLibraryAndEigen) {
  // The model library links nothing but Eigen: no YAML, JSON, Ipopt or ODE header, and of the
  // package only model/ and common/ (the test of the allowed folders).
  for (const Include& inc : includesOf("model")) {
    if (!inc.angle) continue;
    const bool eigen = inc.target.rfind("Eigen/", 0) == 0;
    const bool standard = inc.target.find('/') == std::string::npos &&
                          inc.target.find('.') == std::string::npos;
    EXPECT_TRUE(eigen || standard) << where(inc);
  }
}

TEST(SourceLayout, FunctionScanFindsLongBodies) {
  // The scan itself, on a made-up file: a namespace, a class with an inline member, a function
  // with a lambda, braces in strings and comments, and one body over the limit.
  std::ostringstream src;
  src << "namespace a {\nstruct S {\n  int f() const { return 1; }\n};\n"
      << "int g(int x) {\n  auto h = [](int y) { return y; };  // {\n  const char* s = \"}{\";\n"
      << "  return h(x);\n}\n"
      << "S::S() : v_{1}, w_(2) {\n";
  for (int k = 0; k < kMaxFunctionLines + 5; ++k) src << "  v_ += " << k << ";\n";
  src << "}\n}  // namespace a\n";
  const std::vector<FunctionBody> bodies = functionBodies(src.str());
  std::map<std::string, int> lines;
  for (const FunctionBody& b : bodies) lines[b.name] = std::max(lines[b.name], b.lines);
  EXPECT_EQ(lines.count("f"), 1u);
  EXPECT_EQ(lines["g"], 3);
  EXPECT_EQ(lines["S::S"], kMaxFunctionLines + 5);
}

TEST(SourceLayout, NoFunctionInSrcIsLongerThanTheLimit) {
  // A function over the limit is split along what it does (README.md#source-layout).
  const fs::path src = root() / "src";
  int scanned = 0;
  for (const auto& entry : fs::recursive_directory_iterator(src)) {
    if (!entry.is_regular_file() || !isSource(entry.path())) continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    for (const FunctionBody& b : functionBodies(text.str())) {
      ++scanned;
      EXPECT_LE(b.lines, kMaxFunctionLines)
          << fs::relative(entry.path(), root()).string() << ":" << b.line << ": " << b.name << " has "
          << b.lines << " lines";
    }
  }
  EXPECT_GT(scanned, 100);  // the scan found the package's functions
}
