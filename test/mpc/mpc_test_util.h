#pragma once
// Helpers shared by the MPC gtests.

#include <gtest/gtest.h>
#include <IpIpoptApplication.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <fstream>
#include <sstream>
#include <string>

#include "auv_docking/model/mpc_model.h"
#include "auv_docking/mpc/docking_nlp.h"

namespace auv_docking {
namespace test {

/** A fresh directory of its own under $TMPDIR (else /tmp), for files of one test. */
inline std::string freshTempDir() {
  const char* base = std::getenv("TMPDIR");
  std::string tmpl = std::string(base && *base ? base : "/tmp") + "/auv_docking_test_XXXXXX";
  if (!mkdtemp(&tmpl[0])) {
    ADD_FAILURE() << "mkdtemp(" << tmpl << ") failed";
    return "";
  }
  return tmpl;
}

/** Ipopt's derivative checker (second order; from the variable first_index on if >= 0, else all)
 *  at the NLP's starting point; returns its journal (written as `name` in a fresh temporary
 *  directory, removed afterwards). */
inline std::string runDerivativeChecker(const Ipopt::SmartPtr<DockingNlp>& nlp,
                                        const std::string& name, int first_index = -1) {
  const std::string dir = freshTempDir();
  const std::string file = dir + "/" + name;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("derivative_test",
                                 first_index < 0 ? "second-order" : "only-second-order");
  app->Options()->SetIntegerValue("derivative_test_first_index", first_index < 0 ? -2 : first_index);
  app->Options()->SetNumericValue("derivative_test_tol", 1e-4);
  app->Options()->SetNumericValue("derivative_test_perturbation", 1e-7);
  app->Options()->SetNumericValue("point_perturbation_radius", 0.05);
  app->Options()->SetIntegerValue("max_iter", 0);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("output_file", file);
  app->Options()->SetIntegerValue("file_print_level", 5);
  EXPECT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
  app->OptimizeTNLP(nlp);
  app = nullptr;  // closes the journal
  std::ifstream in(file);
  EXPECT_TRUE(in.good()) << "Ipopt wrote no journal " << file;
  std::stringstream ss;
  ss << in.rdbuf();
  std::remove(file.c_str());
  rmdir(dir.c_str());
  return ss.str();
}

/** A primal guess near (not on) the dynamics: random inputs (±10 N), the model's rollout from x0
 *  under them, plus ±0.05 noise on every state. Sets it on the NLP; returns it if asked. */
inline void setNoisyRolloutGuess(DockingNlp& nlp, const DiscreteModel& dm, const Vec12& x0, int ch,
                                 int ph, std::mt19937& rng, Eigen::MatrixXd* u_guess = nullptr,
                                 Eigen::MatrixXd* x_guess = nullptr) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::MatrixXd u(kNu, ch), x(kNx, ph);
  for (int k = 0; k < ch; ++k)
    for (int a = 0; a < kNu; ++a) u(a, k) = 10.0 * uni(rng);
  Vec12 xi = x0;
  for (int i = 0; i < ph; ++i) {
    xi = dm.step(xi, u.col(std::min(i, ch - 1)));
    Vec12 noise;
    for (int a = 0; a < kNx; ++a) noise(a) = 0.05 * uni(rng);
    x.col(i) = xi + noise;
  }
  nlp.setPrimalGuess(u, x);
  if (u_guess) *u_guess = u;
  if (x_guess) *x_guess = x;
}

}  // namespace test
}  // namespace auv_docking
