// The source layout (docs/README.md#source-layout): each folder of the ROS-free core includes only
// the folders of the libraries below it, so that the library graph of CMakeLists.txt stays acyclic
// and the model stays a plain Eigen library. Reads the package's own sources.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Include {
  std::string file;  // relative to the package
  int line;
  std::string target;  // what is between the quotes or angle brackets
  bool angle;
};

/** Every #include of the .h/.cpp files in src/<part> and include/auv_docking/<part>. */
std::vector<Include> includesOf(const std::string& part) {
  const fs::path root(AUV_DOCKING_SOURCE_DIR);
  const std::regex re("^\\s*#\\s*include\\s*([<\"])([^>\"]+)[>\"]");
  std::vector<Include> out;
  for (const fs::path& dir : {root / "src" / part, root / "include" / "auv_docking" / part}) {
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string ext = entry.path().extension().string();
      if (ext != ".h" && ext != ".cpp") continue;
      std::ifstream in(entry.path());
      std::string text;
      int n = 0;
      while (std::getline(in, text)) {
        ++n;
        std::smatch m;
        if (std::regex_search(text, m, re)) {
          out.push_back({fs::relative(entry.path(), root).string(), n, m[2].str(), m[1].str() == "<"});
        }
      }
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

bool isLoader(const std::string& file) {
  return file.find("_loader.") != std::string::npos;
}

/** The folders of the package each core folder may include (the library graph of CMakeLists.txt;
 *  the loaders of src/config are the library auv_docking_loaders, above the MPC). */
const std::map<std::string, std::set<std::string>>& allowedFolders() {
  static const std::map<std::string, std::set<std::string>> allowed = {
      {"common", {"common"}},
      {"model", {"model", "common"}},
      {"config", {"config", "model", "common"}},
      {"estimation", {"estimation", "model", "common"}},
      {"kkt", {"kkt", "common"}},
      {"mpc", {"mpc", "kkt", "estimation", "config", "model", "common"}},
      {"vision", {"vision", "estimation", "config", "model", "common"}},
      {"sim", {"sim", "vision", "estimation", "config", "model", "common"}},
  };
  return allowed;
}

std::string where(const Include& inc) {
  return inc.file + ":" + std::to_string(inc.line) + " includes " + inc.target;
}

}  // namespace

TEST(SourceLayout, EveryCoreFolderHasSources) {
  // A folder renamed or emptied would make the checks below pass vacuously.
  for (const auto& [part, allowed] : allowedFolders()) {
    EXPECT_FALSE(includesOf(part).empty()) << part;
  }
}

TEST(SourceLayout, CoreFoldersIncludeOnlyTheLibrariesBelowThem) {
  for (const auto& [part, allowed] : allowedFolders()) {
    for (const Include& inc : includesOf(part)) {
      if (inc.angle) continue;
      const std::string folder = packageFolder(inc.target);
      if (folder.empty()) continue;  // a local header of the folder
      std::set<std::string> ok = allowed;
      if (part == "config" && isLoader(inc.file)) {
        // auv_docking_loaders: the MPC's and the scenarios' files, filled into the MPC's settings.
        ok.insert({"mpc", "kkt", "estimation"});
      }
      if (part == "config" && !isLoader(inc.file)) {
        // auv_docking_config sits below the MPC: only the loaders may include them.
        EXPECT_FALSE(isLoader(inc.target)) << where(inc);
      }
      if (inc.file == "include/auv_docking/sim/closed_loop_mpc.h") {
        // The header-only adapter of MpcController for the tools that link the MPC; the
        // simulator library itself does not.
        ok.insert("mpc");
      }
      if (part == "mpc") {
        EXPECT_FALSE(isLoader(inc.target)) << where(inc);
      }
      EXPECT_TRUE(ok.count(folder)) << where(inc) << ": " << part << " may include only its own "
                                    << "folder and the libraries below it";
    }
  }
}

TEST(SourceLayout, CoreHasNoRosIncludes) {
  static const std::regex ros("^(ros|tf2|tf2_ros|rviz|rosgraph_msgs|std_msgs|geometry_msgs|"
                              "nav_msgs|auv_docking/ros|auv_docking/rviz)/");
  for (const auto& [part, allowed] : allowedFolders()) {
    for (const Include& inc : includesOf(part)) {
      EXPECT_FALSE(std::regex_search(inc.target, ros)) << where(inc);
      EXPECT_NE(inc.target.rfind("auv_docking/msg", 0), 0u) << where(inc);
    }
  }
}

TEST(SourceLayout, ModelIncludesOnlyTheStandardLibraryAndEigen) {
  // The model library links nothing but Eigen: no YAML, JSON, Ipopt or ODE header, and of the
  // package only model/ and common/ (the previous test).
  for (const Include& inc : includesOf("model")) {
    if (!inc.angle) continue;
    const bool eigen = inc.target.rfind("Eigen/", 0) == 0;
    const bool standard = inc.target.find('/') == std::string::npos &&
                          inc.target.find('.') == std::string::npos;
    EXPECT_TRUE(eigen || standard) << where(inc);
  }
}
