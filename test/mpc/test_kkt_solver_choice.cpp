// Which KKT solver a build has (cmake/ipopt_kkt.cmake, ipopt_ldl.h) and what the configuration
// may ask for: `auto` is the best one built in, `ldl` without the HSL loader is a ConfigError
// naming the key and the value, and the controller solves with whatever it got. Part of test_mpc,
// and built alone against Ipopt headers without HSLLoader.h by test/build/no_hsl_loader.sh
// (AUV_DOCKING_EXPECT_NO_HSL_LOADER), where MUMPS must do every solve.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "auv_docking/loaders/mpc_settings_loader.h"
#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/kkt/ipopt_ldl.h"
#include "auv_docking/model/docking.h"
#include "auv_docking/mpc/model_plant.h"
#include "auv_docking/mpc/mpc_controller.h"
#include "auv_docking/mpc/mpc_settings.h"

namespace auv_docking {
namespace {

const std::string kMpcFile = std::string(AUV_DOCKING_SOURCE_DIR) + "/config/mpc.yaml";

/** config/mpc.yaml with its linear_solver line set to `value`; the error text or "". */
std::string parseWithLinearSolver(const std::string& value, MpcSettings* out) {
  std::ifstream in(kMpcFile);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "    linear_solver: ";
  const size_t pos = text.find(key);
  if (pos == std::string::npos) return "no linear_solver line in " + kMpcFile;
  text.replace(pos, text.find('\n', pos) - pos, key + value);
  try {
    YamlMap map(YAML::Load(text), "");
    *out = parseMpcSettings(map.getMap("mpc"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string ipoptStringOption(const MpcSettings& s, const std::string& name) {
  for (const IpoptOption& o : ipoptOptions(s)) {
    if (o.name == name) return o.text;
  }
  return "";
}

std::string ipoptLinearSolver(const MpcSettings& s) { return ipoptStringOption(s, "linear_solver"); }

TEST(KktSolverChoice, ConfigurationFollowsTheBuild) {
#ifdef AUV_DOCKING_EXPECT_NO_HSL_LOADER
  ASSERT_FALSE(sparseLdlAvailable()) << "built against Ipopt headers without HSLLoader.h";
#endif
  EXPECT_EQ(defaultLinearSolver(), sparseLdlAvailable() ? "ldl" : "mumps");
  EXPECT_EQ(MpcSettings().linear_solver, defaultLinearSolver());
  MpcSettings s;
  // The shipped file says auto: the best solver built in.
  ASSERT_EQ(parseWithLinearSolver("auto", &s), "");
  EXPECT_EQ(s.linear_solver, defaultLinearSolver());
  EXPECT_EQ(loadMpcSettings(kMpcFile).linear_solver, defaultLinearSolver());
  ASSERT_EQ(parseWithLinearSolver("mumps", &s), "");
  EXPECT_EQ(ipoptLinearSolver(s), "mumps");
  // MUMPS does not check its own steps: Ipopt's residual check stays on whatever the file says.
  ASSERT_TRUE(s.fast_step_computation);
  EXPECT_EQ(ipoptStringOption(s, "fast_step_computation"), "no");
  const std::string err = parseWithLinearSolver("ldl", &s);
  if (sparseLdlAvailable()) {
    EXPECT_EQ(err, "");
    EXPECT_EQ(ipoptLinearSolver(s), "ma27");  // SparseLdl installed as Ipopt's MA27
    EXPECT_EQ(ipoptStringOption(s, "fast_step_computation"), "yes");  // it verifies itself
    EXPECT_TRUE(sparseLdlRegistered());
  } else {
    // Asked for by name and not there: an error naming the key and the value, not mumps.
    EXPECT_NE(err.find("mpc.solver.linear_solver"), std::string::npos) << err;
    EXPECT_NE(err.find("got ldl"), std::string::npos) << err;
    EXPECT_NE(err.find("HSL loader"), std::string::npos) << err;
    // The same for settings built in code.
    MpcSettings code;
    code.linear_solver = "ldl";
    EXPECT_THROW(validateMpcSettings(code), ConfigError);
    EXPECT_THROW(ipoptOptions(code), ConfigError);
    EXPECT_FALSE(registerSparseLdlWithIpopt());
    EXPECT_FALSE(sparseLdlRegistered());
  }
}

TEST(KktSolverChoice, ClosedLoopSolvesWithTheDefaultSolver) {
  const VehicleConfig veh =
      loadVehicleConfig(std::string(AUV_DOCKING_SOURCE_DIR) + "/config/bluerov2_heavy.yaml");
  MpcSettings s = loadMpcSettings(kMpcFile);
  s.time_budget_ms = 0.0;  // no dependence on the machine's speed
  ASSERT_EQ(s.linear_solver, defaultLinearSolver());
#ifdef AUV_DOCKING_EXPECT_NO_HSL_LOADER
  ASSERT_EQ(ipoptLinearSolver(s), "mumps");
#endif
  Vec12 x_auv = Vec12::Zero(), x_ds = Vec12::Zero();
  x_ds(2) = -2.0;
  x_auv.head<3>() = Vec3(3.5, 0.4, -2.3);
  x_auv(5) = M_PI;
  ModelPlant plant(veh, veh, x_auv, x_ds, 0.002);
  MpcController mpc(s, veh, veh);
  const double d0 = connectorError(plant.auvState(), plant.dsState(), veh.docking).norm();
  for (int k = 0; k < 50; ++k) {
    const MpcResult r = mpc.step(plant.time(), plant.auvState(), plant.dsState());
    ASSERT_TRUE(r.status == SolveStatus::kSolved || r.status == SolveStatus::kAcceptable)
        << "step " << k << ": " << toString(r.status);
    ASSERT_FALSE(r.used_fallback) << "step " << k;
    ASSERT_TRUE(r.command.allFinite()) << "step " << k;
    EXPECT_LE(r.command.cwiseAbs().maxCoeff(), veh.params.thrust_max + 1e-6) << "step " << k;
    plant.advance(s.dt, r.command, Vec6::Zero());
  }
  // One second of the loop closes the connector distance.
  const double d1 = connectorError(plant.auvState(), plant.dsState(), veh.docking).norm();
  EXPECT_LT(d1, 0.8 * d0) << "connector distance " << d0 << " m -> " << d1 << " m";
}

}  // namespace
}  // namespace auv_docking
