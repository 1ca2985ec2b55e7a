#include "auv_docking/mpc/scenario.h"

namespace auv_docking {

Vec12 makeState(const Vec3& position, const Vec3& rpy, const Vec3& linear_velocity_body,
                const Vec3& angular_velocity_body) {
  Vec12 x;
  x << position, rpy, linear_velocity_body, angular_velocity_body;
  return x;
}

void applyMpcOverrides(const MpcOverrides& o, MpcSettings* s) {
  if (o.horizon) s->horizon = *o.horizon;
  if (o.control_horizon) s->control_horizon = *o.control_horizon;
  if (o.dt) s->dt = *o.dt;
  if (o.predict) s->predict = *o.predict;
  if (o.ds_fov) s->ds_fov = *o.ds_fov;
  if (o.auv_fov) s->auv_fov = *o.auv_fov;
  if (o.soft) s->soft = *o.soft;
  if (o.predictor) s->predictor.type = predictorFromString(*o.predictor);
  if (o.time_budget_ms) s->time_budget_ms = *o.time_budget_ms;
  validateMpcSettings(*s);
}

}  // namespace auv_docking
