#include "auv_docking/sim/run_csv.h"

#include <cmath>

#include "auv_docking/model/docking.h"
#include "auv_docking/model/docking_metrics.h"
#include "auv_docking/model/kinematics.h"

namespace auv_docking {
namespace {
constexpr double kDeg = 180.0 / M_PI;
}  // namespace

RunCsvRow runCsvRowFromStates(double t, const Vec12& x_auv, const Vec12& x_ds, const VehicleConfig& auv,
                              const VehicleConfig& ds) {
  RunCsvRow r;
  r.t = t;
  r.x_auv = x_auv;
  r.x_ds = x_ds;
  r.x_dp = dockedPoseState(x_ds, auv.docking.dockedPoseInDs());
  r.connector_error = connectorError(x_auv, x_ds, auv.docking);
  r.docked = isDocked(x_auv, x_ds, auv.docking);
  const CoVisibility fov = coVisibility(x_auv, x_ds, auv.camera, ds.camera);
  r.fov_excess_auv_camera = fov.excess_auv_camera;
  r.fov_excess_ds_camera = fov.excess_ds_camera;
  return r;
}

void writeRunCsvHeader(std::ostream& out, const std::vector<std::string>& extra_columns) {
  static const char* kState[12] = {"x", "y", "z", "roll", "pitch", "yaw",
                                   "u", "v", "w", "p", "q", "r"};
  out << "t";
  for (const char* who : {"auv", "ds", "dp"}) {
    for (const char* s : kState) out << "," << who << "_" << s;
  }
  for (int i = 1; i <= kNu; ++i) out << ",cmd_" << i;
  for (int i = 1; i <= kNu; ++i) out << ",thrust_" << i;
  out << ",connector_dx,connector_dy,connector_dz,docked,fov_excess_deg_auv_camera,"
         "fov_excess_deg_ds_camera,tau_hat_fx,tau_hat_fy,tau_hat_fz,tau_hat_mx,tau_hat_my,"
         "tau_hat_mz,contact,latched";
  for (const std::string& c : extra_columns) out << "," << c;
  out << "\n";
}

void writeRunCsvRow(std::ostream& out, const RunCsvRow& s) {
  const std::streamsize precision = out.precision(9);
  out << s.t;
  for (const Vec12* x : {&s.x_auv, &s.x_ds, &s.x_dp}) {
    for (int i = 0; i < kNx; ++i) out << "," << (*x)(i);
  }
  for (int i = 0; i < kNu; ++i) out << "," << s.command(i);
  for (int i = 0; i < kNu; ++i) out << "," << s.applied(i);
  out << "," << s.connector_error(0) << "," << s.connector_error(1) << "," << s.connector_error(2)
      << "," << (s.docked ? 1 : 0) << "," << kDeg * s.fov_excess_auv_camera << ","
      << kDeg * s.fov_excess_ds_camera;
  for (int i = 0; i < 6; ++i) out << "," << s.wrench_estimate(i);
  out << "," << (s.in_contact ? 1 : 0) << "," << (s.latched ? 1 : 0);
  for (double v : s.extra) out << "," << v;
  out << "\n";
  out.precision(precision);
}

}  // namespace auv_docking
