#pragma once
// The per-period CSV of a run, one format for every runner: the ROS run recorder
// (src/ros/run_recorder.cpp) and the in-process replay (montecarlo --replay --csv) write it with
// these functions, and scripts/plot_run reads it by column name.
//
// Columns: t, auv_<s>, ds_<s>, dp_<s> for s in x y z roll pitch yaw u v w p q r (true states; dp
// the docked pose of the true DS), cmd_1..8 (commanded thrust [N]), thrust_1..8 (applied [N]),
// connector_dx/dy/dz (connectorError [m]), docked (0/1), fov_excess_deg_auv_camera,
// fov_excess_deg_ds_camera, tau_hat_fx/fy/fz/mx/my/mz (the MPC's wrench estimate; nan where the
// runner does not have it), contact, latched (0/1); then the runner's extra columns, if any.
#include <ostream>
#include <string>
#include <vector>

#include "auv_docking/config/vehicle_config.h"
#include "auv_docking/model/types.h"

namespace auv_docking {

/** One control period of a run, as the CSV writes it. */
struct RunCsvRow {
  double t = 0.0;
  Vec12 x_auv = Vec12::Zero();
  Vec12 x_ds = Vec12::Zero();
  /** Docked-pose state of the true DS (dockedPoseState). */
  Vec12 x_dp = Vec12::Zero();
  Vec8 command = Vec8::Zero();
  Vec8 applied = Vec8::Zero();
  Vec3 connector_error = Vec3::Zero();
  bool docked = false;
  /** fovExcessAngle of each camera [rad] (written in degrees). */
  double fov_excess_auv_camera = 0.0;
  double fov_excess_ds_camera = 0.0;
  Vec6 wrench_estimate = Vec6::Zero();
  bool in_contact = false;
  bool latched = false;
  /** Values of the runner's extra columns, in the order of their names in writeRunCsvHeader. */
  std::vector<double> extra;
};

/** The row of the true states x_auv, x_ds: docked pose, connector error, docked flag and the
 *  cameras' excess angles from the AUV's geometry and both cameras; the rest left at its defaults. */
RunCsvRow runCsvRowFromStates(double t, const Vec12& x_auv, const Vec12& x_ds, const VehicleConfig& auv,
                              const VehicleConfig& ds);

/** The header line (with its newline), the shared columns then `extra_columns`. */
void writeRunCsvHeader(std::ostream& out, const std::vector<std::string>& extra_columns = {});

/** One row (with its newline); `row.extra` must have as many values as the header's extra columns. */
void writeRunCsvRow(std::ostream& out, const RunCsvRow& row);

}  // namespace auv_docking
