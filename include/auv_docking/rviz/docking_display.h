#pragma once
// RViz display of a docking run (thesis Figs. 6.1, 6.2): both FOV pyramids (auv_docking/FovPyramids),
// the predicted AUV, DP and DS paths (nav_msgs/Path), the two vehicles and connectors (TF), coloured
// by the constraint and docking state (auv_docking/DockingStatus). The display owns the properties,
// the subscriptions and the TF look-ups; the visuals (docking_visuals.h) own the Ogre objects.
#ifndef Q_MOC_RUN
#include <nav_msgs/Path.h>
#include <ros/subscriber.h>
#include <rviz/display.h>

#include <array>
#include <memory>
#include <string>

#include "auv_docking/DockingStatus.h"
#include "auv_docking/FovPyramids.h"
#include "auv_docking/PhysicalDocking.h"
#include "auv_docking/rviz/docking_visuals.h"
#include "auv_docking/rviz/fov_geometry.h"
#endif

namespace rviz {
class BoolProperty;
class ColorProperty;
class FloatProperty;
class RosTopicProperty;
class TfFrameProperty;
}  // namespace rviz

namespace auv_docking {
namespace rviz_plugin {

class DockingDisplay : public rviz::Display {
  Q_OBJECT
 public:
  DockingDisplay();
  ~DockingDisplay() override;

  void update(float wall_dt, float ros_dt) override;
  void reset() override;

 protected:
  void onInitialize() override;
  void onEnable() override;
  void onDisable() override;
  void fixedFrameChanged() override;

 private Q_SLOTS:
  void updateTopics();
  void updateAppearance();
  void updateGeometry();

 private:
  /** The three predicted paths. */
  enum PathIndex { kAuvPath = 0, kDpPath = 1, kDsPath = 2, kNumPaths = 3 };

  void subscribe();
  void unsubscribe();
  void fovCallback(const FovPyramids::ConstPtr& msg);
  void statusCallback(const DockingStatus::ConstPtr& msg);
  void physicalCallback(const PhysicalDocking::ConstPtr& msg);
  void pathCallback(int index, const nav_msgs::Path::ConstPtr& msg);
  DockingColours colours() const;
  bool dockedShown() const;
  /** Poses the visual of a message frame in the fixed frame; false (and a status) on failure. */
  bool frameToFixed(const std::string& frame, const QString& status_name, Ogre::Vector3* position,
                    Ogre::Quaternion* orientation);
  void updateVehicles();
  void clearVisuals();

  // Topics.
  rviz::RosTopicProperty* fov_topic_;
  rviz::RosTopicProperty* status_topic_;
  rviz::RosTopicProperty* physical_topic_;
  std::array<rviz::RosTopicProperty*, kNumPaths> path_topics_;
  // Pyramids.
  rviz::BoolProperty* show_pyramids_;
  rviz::ColorProperty* auv_colour_;
  rviz::ColorProperty* ds_colour_;
  rviz::ColorProperty* violated_colour_;
  rviz::ColorProperty* docked_colour_;
  rviz::FloatProperty* alpha_;
  rviz::FloatProperty* pyramid_depth_;
  rviz::BoolProperty* close_base_;
  rviz::BoolProperty* show_normals_;
  rviz::FloatProperty* normal_length_;
  rviz::BoolProperty* dim_disabled_;
  rviz::BoolProperty* latch_docked_;
  rviz::FloatProperty* line_width_;
  rviz::FloatProperty* path_width_;
  // Paths.
  std::array<rviz::BoolProperty*, kNumPaths> show_path_;
  std::array<rviz::ColorProperty*, kNumPaths> path_colour_;
  // Vehicles and connectors.
  rviz::BoolProperty* show_vehicles_;
  rviz::BoolProperty* show_connectors_;
  std::array<rviz::TfFrameProperty*, 2> body_frame_;       // auv, ds
  std::array<rviz::TfFrameProperty*, 2> connector_frame_;  // auv, ds
  rviz::FloatProperty* vehicle_alpha_;
  // Physical docking: funnel, probe, contact points.
  rviz::BoolProperty* show_physical_;
  rviz::ColorProperty* contact_colour_;
  rviz::FloatProperty* contact_size_;

  ros::Subscriber fov_sub_;
  ros::Subscriber status_sub_;
  ros::Subscriber physical_sub_;
  std::array<ros::Subscriber, kNumPaths> path_subs_;

  FovPyramids::ConstPtr last_fov_;
  DockingStatus::ConstPtr last_status_;
  PhysicalDocking::ConstPtr last_physical_;
  std::array<nav_msgs::Path::ConstPtr, kNumPaths> last_path_;
  unsigned fov_count_ = 0;

  std::array<std::unique_ptr<FovPyramidVisual>, 2> pyramids_;  // auv, ds
  std::array<std::unique_ptr<PathVisual>, kNumPaths> paths_;
  std::array<std::unique_ptr<VehicleVisual>, 2> vehicles_;  // auv, ds
  std::unique_ptr<PhysicalDockingVisual> physical_;
};

}  // namespace rviz_plugin
}  // namespace auv_docking
