// The source layout (README.md#source-layout): each folder of the ROS-free core includes only the
// folders of the libraries below it, the include graph between the folders of src/ and
// include/auv_docking/ has no cycle, no header of mpc/ pulls in yaml-cpp, and the model stays a
// plain Eigen library. Everything is checked by folder, never by file name. Reads the package's
// own sources.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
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
