#include "auv_docking/ros/conversions.h"

#include <cmath>
#include <sstream>

namespace auv_docking {

namespace {

Eigen::Quaterniond quaternionOf(const Vec3& rpy) {
  Eigen::Quaterniond q(rotation(rpy));
  q.normalize();
  return q;
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

geometry_msgs::Pose poseToMsg(const Pose& pose) {
  geometry_msgs::Pose m;
  m.position.x = pose.p(0);
  m.position.y = pose.p(1);
  m.position.z = pose.p(2);
  const Eigen::Quaterniond q = quaternionOf(pose.rpy);
  m.orientation.w = q.w();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  return m;
}

geometry_msgs::Transform poseToTransform(const Pose& pose) {
  const geometry_msgs::Pose m = poseToMsg(pose);
  geometry_msgs::Transform t;
  t.translation.x = m.position.x;
  t.translation.y = m.position.y;
  t.translation.z = m.position.z;
  t.rotation = m.orientation;
  return t;
}

nav_msgs::Odometry stateToOdometry(const Vec12& x, const ros::Time& stamp,
                                   const std::string& world_frame, const std::string& body_frame) {
  nav_msgs::Odometry o;
  o.header.stamp = stamp;
  o.header.frame_id = world_frame;
  o.child_frame_id = body_frame;
  o.pose.pose = poseToMsg(Pose(x.segment<3>(idx::kPos), x.segment<3>(idx::kAtt)));
  // REP-105: the twist is expressed in the child (body) frame.
  o.twist.twist.linear.x = x(idx::kLin + 0);
  o.twist.twist.linear.y = x(idx::kLin + 1);
  o.twist.twist.linear.z = x(idx::kLin + 2);
  o.twist.twist.angular.x = x(idx::kAng + 0);
  o.twist.twist.angular.y = x(idx::kAng + 1);
  o.twist.twist.angular.z = x(idx::kAng + 2);
  return o;
}

bool odometryToState(const nav_msgs::Odometry& odom, Vec12* x, std::string* why) {
  const auto& p = odom.pose.pose.position;
  const auto& q = odom.pose.pose.orientation;
  const auto& v = odom.twist.twist.linear;
  const auto& w = odom.twist.twist.angular;
  const struct {
    const char* name;
    double value;
  } fields[] = {{"pose.position.x", p.x},      {"pose.position.y", p.y},
                {"pose.position.z", p.z},      {"pose.orientation.x", q.x},
                {"pose.orientation.y", q.y},   {"pose.orientation.z", q.z},
                {"pose.orientation.w", q.w},   {"twist.linear.x", v.x},
                {"twist.linear.y", v.y},       {"twist.linear.z", v.z},
                {"twist.angular.x", w.x},      {"twist.angular.y", w.y},
                {"twist.angular.z", w.z}};
  for (const auto& f : fields) {
    if (!finite(f.value)) {
      if (why) {
        std::ostringstream os;
        os << f.name << " is " << f.value;
        *why = os.str();
      }
      return false;
    }
  }
  Eigen::Quaterniond quat(q.w, q.x, q.y, q.z);
  const double n = quat.norm();
  if (!(std::abs(n - 1.0) <= kQuaternionNormTolerance)) {
    if (why) {
      std::ostringstream os;
      os << "pose.orientation (w " << q.w << ", x " << q.x << ", y " << q.y << ", z " << q.z
         << ") has norm " << n << ", not 1 (tolerance " << kQuaternionNormTolerance << ")";
      *why = os.str();
    }
    return false;
  }
  quat.coeffs() /= n;
  Vec12 out;
  out << p.x, p.y, p.z, eulerFromRotation(quat.toRotationMatrix()), v.x, v.y, v.z, w.x, w.y, w.z;
  *x = out;
  return true;
}

static_assert(kNu == 8, "msg/ThrusterCommand.msg carries float64[8] forces");

ThrusterCommand thrustToMsg(const Vec8& f, const ros::Time& stamp) {
  ThrusterCommand m;
  m.header.stamp = stamp;
  for (int i = 0; i < kNu; ++i) m.forces[i] = f(i);
  return m;
}

bool msgToThrust(const ThrusterCommand& msg, Vec8* f, std::string* why) {
  Vec8 out;
  for (int i = 0; i < kNu; ++i) {
    out(i) = msg.forces[i];
    if (!finite(out(i))) {
      if (why) {
        std::ostringstream os;
        os << "thruster " << (i + 1) << " force is " << out(i);
        *why = os.str();
      }
      return false;
    }
  }
  *f = out;
  return true;
}

nav_msgs::Path statesToPath(const Eigen::MatrixXd& states, const ros::Time& stamp, double dt,
                            int first_offset, const std::string& frame) {
  nav_msgs::Path path;
  path.header.stamp = stamp;
  path.header.frame_id = frame;
  if (states.rows() < 6) return path;
  path.poses.resize(states.cols());
  for (int i = 0; i < states.cols(); ++i) {
    auto& ps = path.poses[i];
    ps.header.frame_id = frame;
    ps.header.stamp = stamp + ros::Duration(dt * (first_offset + i));
    ps.pose = poseToMsg(Pose(states.col(i).segment<3>(idx::kPos), states.col(i).segment<3>(idx::kAtt)));
  }
  return path;
}

VehicleFovPyramid pyramidToMsg(const FovPyramid& pyramid, double depth, const std::string& vehicle,
                               const std::string& observed, const Vec3& observed_point) {
  VehicleFovPyramid m;
  m.vehicle = vehicle;
  m.observed = observed;
  m.depth = depth;
  m.apex.x = pyramid.apex(0);
  m.apex.y = pyramid.apex(1);
  m.apex.z = pyramid.apex(2);
  for (int k = 0; k < 4; ++k) {
    // The core's base vertices are at unit depth along the optical axis (4.6).
    const Vec3 v = pyramid.apex + depth * (pyramid.vertices[k] - pyramid.apex);
    m.vertices[k].x = v(0);
    m.vertices[k].y = v(1);
    m.vertices[k].z = v(2);
    m.normals[k].x = pyramid.normals[k](0);
    m.normals[k].y = pyramid.normals[k](1);
    m.normals[k].z = pyramid.normals[k](2);
  }
  m.margin = fovMargin(pyramid, observed_point);
  m.violated = m.margin < 0.0;
  return m;
}

PhysicalDocking physicalDockingToMsg(const VehicleConfig& auv, const VehicleConfig& ds,
                                     const Vec12& x_auv, const Vec12& x_ds,
                                     const ContactReport& report,
                                     const std::vector<ContactPoint>& contacts,
                                     const ros::Time& stamp, const std::string& frame) {
  PhysicalDocking m;
  m.header.stamp = stamp;
  m.header.frame_id = frame;
  m.latched = report.latched;
  m.latch_time = report.latch_time;
  m.contact_episodes = report.contact_episodes;
  m.impact_speed = report.impact_speed;
  m.peak_contact_force = report.peak_contact_force;
  auto point = [](const Vec3& p) {
    geometry_msgs::Point q;
    q.x = p(0);
    q.y = p(1);
    q.z = p(2);
    return q;
  };
  for (const ContactPoint& c : contacts) {
    m.contact_points.push_back(point(c.position));
    geometry_msgs::Vector3 n;
    n.x = c.normal(0);
    n.y = c.normal(1);
    n.z = c.normal(2);
    m.contact_normals.push_back(n);
    m.contact_forces.push_back(c.normal_force);
  }
  const Pose ds_pose = poseOf(x_ds), auv_pose = poseOf(x_auv);
  for (const BoxShape& b : receptacleBoxes(ds.collision.geometry, ds.docking.ds_connector_in_ds.p)) {
    Eigen::Quaterniond q(Mat3(ds_pose.R() * b.R));
    q.normalize();
    geometry_msgs::Pose pose;
    pose.position = point(ds_pose.p + ds_pose.R() * b.center);
    pose.orientation.w = q.w();
    pose.orientation.x = q.x();
    pose.orientation.y = q.y();
    pose.orientation.z = q.z();
    m.receptacle_boxes.push_back(pose);
    geometry_msgs::Vector3 size;
    size.x = b.size(0);
    size.y = b.size(1);
    size.z = b.size(2);
    m.receptacle_box_sizes.push_back(size);
  }
  const CapsuleShape probe = probeCapsule(auv.collision.geometry, auv.docking.auv_connector_in_auv.p);
  m.probe_start = point(auv_pose.p + auv_pose.R() * probe.a);
  m.probe_end = point(auv_pose.p + auv_pose.R() * probe.b);
  m.probe_radius = probe.radius;
  return m;
}

}  // namespace auv_docking
