#include "auv_docking/rviz/docking_display.h"

#include <OgreSceneNode.h>
#include <pluginlib/class_list_macros.hpp>
#include <rviz/display_context.h>
#include <rviz/frame_manager.h>
#include <rviz/properties/bool_property.h>
#include <rviz/properties/color_property.h>
#include <rviz/properties/float_property.h>
#include <rviz/properties/ros_topic_property.h>
#include <rviz/properties/status_property.h>
#include <rviz/properties/tf_frame_property.h>

#include <boost/bind/bind.hpp>

namespace auv_docking {
namespace rviz_plugin {

namespace {

using rviz::StatusProperty;

Rgba toRgba(const QColor& c, float alpha) {
  return Rgba{static_cast<float>(c.redF()), static_cast<float>(c.greenF()),
              static_cast<float>(c.blueF()), alpha};
}

// BlueROV2 Heavy hull, length × width × height [m] (Blue Robotics datasheet).
const Vec3 kHullSize(0.457, 0.575, 0.254);
constexpr double kConnectorDiameter = 0.08;
constexpr double kConnectorLength = 0.15;
// Alpha factor of a pyramid whose constraint the MPC does not enforce.
constexpr float kDisabledAlpha = 0.35f;

const char* const kVehicleName[2] = {"AUV", "DS"};
const char* const kVehicleId[2] = {"auv", "ds"};
const char* const kPathName[3] = {"AUV Path", "DP Path", "DS Path"};

}  // namespace

DockingDisplay::DockingDisplay() {
  fov_topic_ = new rviz::RosTopicProperty(
      "FOV Topic", "/mpc/fov_pyramids", QString::fromStdString(ros::message_traits::datatype<FovPyramids>()),
      "auv_docking/FovPyramids: both co-visibility pyramids (docs/model.md#co-visibility).", this, SLOT(updateTopics()));
  status_topic_ = new rviz::RosTopicProperty(
      "Status Topic", "/mpc/docking_status",
      QString::fromStdString(ros::message_traits::datatype<DockingStatus>()),
      "auv_docking/DockingStatus: switches everything to the docked colour.", this,
      SLOT(updateTopics()));
  physical_topic_ = new rviz::RosTopicProperty(
      "Physical Docking Topic", "/sim/physical_docking",
      QString::fromStdString(ros::message_traits::datatype<PhysicalDocking>()),
      "auv_docking/PhysicalDocking: the DS's funnel, the AUV's probe, the contact points and the "
      "latch (published by the simulator when the scenario has physical_docking: true).",
      this, SLOT(updateTopics()));
  const char* path_defaults[kNumPaths] = {"/mpc/predicted_auv_path", "/mpc/predicted_dp_path",
                                          "/mpc/predicted_ds_path"};
  const char* path_help[kNumPaths] = {"The AUV trajectory predicted by the MPC.",
                                      "The docked-pose references over the horizon.",
                                      "The predicted DS trajectory."};
  const QColor path_colours[kNumPaths] = {QColor(255, 220, 0), QColor(0, 230, 230),
                                          QColor(210, 210, 255)};
  for (int i = 0; i < kNumPaths; ++i) {
    path_topics_[i] = new rviz::RosTopicProperty(
        QString(kPathName[i]) + " Topic", path_defaults[i],
        QString::fromStdString(ros::message_traits::datatype<nav_msgs::Path>()), path_help[i], this,
        SLOT(updateTopics()));
  }

  show_pyramids_ = new rviz::BoolProperty("Show Pyramids", true, "Draw both FOV pyramids.", this,
                                          SLOT(updateGeometry()));
  auv_colour_ = new rviz::ColorProperty("AUV Colour", QColor(255, 64, 200),
                                        "AUV pyramid, hull and connector.", this,
                                        SLOT(updateAppearance()));
  ds_colour_ = new rviz::ColorProperty("DS Colour", QColor(51, 110, 255),
                                       "DS pyramid, hull and connector.", this,
                                       SLOT(updateAppearance()));
  violated_colour_ = new rviz::ColorProperty(
      "Violated Colour", QColor(255, 26, 26),
      "Pyramid whose observed vehicle centre is outside it (constraint violated).", this,
      SLOT(updateAppearance()));
  docked_colour_ = new rviz::ColorProperty("Docked Colour", QColor(38, 220, 60),
                                           "Everything once docked.", this,
                                           SLOT(updateAppearance()));
  alpha_ = new rviz::FloatProperty("Alpha", 0.3f, "Translucency of the pyramid faces.", this,
                                   SLOT(updateAppearance()));
  alpha_->setMin(0.0f);
  alpha_->setMax(1.0f);
  pyramid_depth_ = new rviz::FloatProperty(
      "Pyramid Depth", 0.0f, "Depth of the drawn base along the optical axis [m]; 0 = the message's.",
      this, SLOT(updateGeometry()));
  pyramid_depth_->setMin(0.0f);
  close_base_ = new rviz::BoolProperty("Close Base", true, "Draw the base of each pyramid.", this,
                                       SLOT(updateGeometry()));
  show_normals_ = new rviz::BoolProperty(
      "Show Normals", false, "Arrows of the outward plane normals at the face centres (Fig. 6.1).",
      this, SLOT(updateGeometry()));
  normal_length_ = new rviz::FloatProperty("Normal Length", 0.3f, "Length of the normal arrows [m].",
                                           show_normals_, SLOT(updateGeometry()), this);
  normal_length_->setMin(0.01f);
  dim_disabled_ = new rviz::BoolProperty(
      "Dim Disabled Constraints", true,
      "Draw a pyramid fainter when the MPC does not enforce its constraint in this run.", this,
      SLOT(updateAppearance()));
  latch_docked_ = new rviz::BoolProperty(
      "Latch Docked", true, "Keep the docked colour after the first docking (docked_once).", this,
      SLOT(updateAppearance()));
  line_width_ = new rviz::FloatProperty("Outline Width", 0.015f,
                                        "Width of the pyramid outlines [m].", this,
                                        SLOT(updateGeometry()));
  line_width_->setMin(0.001f);
  path_width_ = new rviz::FloatProperty("Path Width", 0.03f, "Width of the predicted paths [m].",
                                        this, SLOT(updateGeometry()));
  path_width_->setMin(0.001f);

  for (int i = 0; i < kNumPaths; ++i) {
    show_path_[i] = new rviz::BoolProperty(QString("Show ") + kPathName[i], true, path_help[i], this,
                                           SLOT(updateGeometry()));
    path_colour_[i] = new rviz::ColorProperty(QString(kPathName[i]) + " Colour", path_colours[i],
                                              path_help[i], show_path_[i], SLOT(updateAppearance()),
                                              this);
  }

  show_vehicles_ = new rviz::BoolProperty("Show Vehicles", true,
                                          "BlueROV2 Heavy hull boxes at the body frames (Fig. 6.2).",
                                          this, SLOT(updateAppearance()));
  show_connectors_ = new rviz::BoolProperty("Show Connectors", true,
                                            "Connector cylinders at the connector frames.", this,
                                            SLOT(updateAppearance()));
  vehicle_alpha_ = new rviz::FloatProperty("Vehicle Alpha", 0.8f, "Opacity of hulls and connectors.",
                                           this, SLOT(updateAppearance()));
  vehicle_alpha_->setMin(0.0f);
  vehicle_alpha_->setMax(1.0f);
  show_physical_ = new rviz::BoolProperty(
      "Show Physical Docking", true,
      "The funnel and probe in the vehicle colours, amber while they touch, in the docked colour "
      "once latched; the contact points as spheres.",
      this, SLOT(updateGeometry()));
  contact_colour_ = new rviz::ColorProperty("Contact Colour", QColor(255, 170, 0),
                                            "Funnel and probe while the vehicles touch, and the "
                                            "contact points.",
                                            show_physical_, SLOT(updateAppearance()), this);
  contact_size_ = new rviz::FloatProperty("Contact Point Size", 0.03f,
                                          "Diameter of the contact-point spheres [m].",
                                          show_physical_, SLOT(updateGeometry()), this);
  contact_size_->setMin(0.001f);
  const char* body_defaults[2] = {"auv/base_link", "ds/base_link"};
  const char* connector_defaults[2] = {"auv/connector", "ds/connector"};
  for (int v = 0; v < 2; ++v) {
    body_frame_[v] = new rviz::TfFrameProperty(QString(kVehicleName[v]) + " Body Frame",
                                               body_defaults[v], "TF frame of the hull.",
                                               show_vehicles_, nullptr, false);
    connector_frame_[v] = new rviz::TfFrameProperty(QString(kVehicleName[v]) + " Connector Frame",
                                                    connector_defaults[v],
                                                    "TF frame of the connector.", show_connectors_,
                                                    nullptr, false);
  }
}

DockingDisplay::~DockingDisplay() {
  unsubscribe();
  clearVisuals();
}

void DockingDisplay::onInitialize() {
  for (int v = 0; v < 2; ++v) {
    body_frame_[v]->setFrameManager(context_->getFrameManager());
    connector_frame_[v]->setFrameManager(context_->getFrameManager());
    pyramids_[v] = std::make_unique<FovPyramidVisual>(scene_manager_, scene_node_);
    vehicles_[v] = std::make_unique<VehicleVisual>(scene_manager_, scene_node_);
    vehicles_[v]->setSizes(kHullSize, kConnectorDiameter, kConnectorLength);
  }
  for (int i = 0; i < kNumPaths; ++i) {
    paths_[i] = std::make_unique<PathVisual>(scene_manager_, scene_node_);
  }
  physical_ = std::make_unique<PhysicalDockingVisual>(scene_manager_, scene_node_);
  physical_->setVisible(false);
  updateAppearance();
}

void DockingDisplay::onEnable() {
  scene_node_->setVisible(true);
  subscribe();
}

void DockingDisplay::onDisable() {
  unsubscribe();
  scene_node_->setVisible(false);
}

void DockingDisplay::reset() {
  rviz::Display::reset();
  last_fov_.reset();
  last_status_.reset();
  last_physical_.reset();
  for (auto& p : last_path_) p.reset();
  fov_count_ = 0;
  updateGeometry();
}

void DockingDisplay::fixedFrameChanged() { updateGeometry(); }

void DockingDisplay::updateTopics() {
  unsubscribe();
  reset();
  if (isEnabled()) subscribe();
}

void DockingDisplay::subscribe() {
  if (!isEnabled()) return;
  auto sub = [this](rviz::RosTopicProperty* topic, const QString& name, auto&& make) {
    const std::string t = topic->getTopicStd();
    if (t.empty()) {
      setStatus(StatusProperty::Warn, name, "No topic set");
      return ros::Subscriber();
    }
    try {
      ros::Subscriber s = make(t);
      setStatus(StatusProperty::Warn, name, "No message received yet");
      return s;
    } catch (const ros::Exception& e) {
      setStatus(StatusProperty::Error, name, QString("Error subscribing: ") + e.what());
      return ros::Subscriber();
    }
  };
  fov_sub_ = sub(fov_topic_, "FOV Topic", [this](const std::string& t) {
    return update_nh_.subscribe(t, 2, &DockingDisplay::fovCallback, this);
  });
  status_sub_ = sub(status_topic_, "Status Topic", [this](const std::string& t) {
    return update_nh_.subscribe(t, 2, &DockingDisplay::statusCallback, this);
  });
  physical_sub_ = sub(physical_topic_, "Physical Docking Topic", [this](const std::string& t) {
    return update_nh_.subscribe(t, 2, &DockingDisplay::physicalCallback, this);
  });
  for (int i = 0; i < kNumPaths; ++i) {
    path_subs_[i] = sub(path_topics_[i], QString(kPathName[i]), [this, i](const std::string& t) {
      return update_nh_.subscribe<nav_msgs::Path>(
          t, 2, boost::bind(&DockingDisplay::pathCallback, this, i, boost::placeholders::_1));
    });
  }
}

void DockingDisplay::unsubscribe() {
  fov_sub_.shutdown();
  status_sub_.shutdown();
  physical_sub_.shutdown();
  for (auto& s : path_subs_) s.shutdown();
}

void DockingDisplay::fovCallback(const FovPyramids::ConstPtr& msg) {
  const std::string error = fovPyramidsError(*msg);
  if (!error.empty()) {
    // Shown in the display's status, once per message, never logged.
    setStatus(StatusProperty::Error, "FOV Topic", QString::fromStdString("Invalid pyramids: " + error));
    last_fov_.reset();
    updateGeometry();
    return;
  }
  ++fov_count_;
  setStatus(StatusProperty::Ok, "FOV Topic", QString("%1 messages received").arg(fov_count_));
  last_fov_ = msg;
  updateGeometry();
}

void DockingDisplay::statusCallback(const DockingStatus::ConstPtr& msg) {
  last_status_ = msg;
  setStatus(StatusProperty::Ok, "Status Topic",
            QString(msg->docked ? "docked" : (msg->docked_once ? "docked before" : "not docked")) +
                QString(", connector distance %1 m").arg(msg->connector_distance, 0, 'f', 3));
  updateAppearance();
}

void DockingDisplay::physicalCallback(const PhysicalDocking::ConstPtr& msg) {
  const std::string error = physicalDockingError(*msg);
  if (!error.empty()) {
    setStatus(StatusProperty::Error, "Physical Docking Topic",
              QString::fromStdString("Invalid physical docking message: " + error));
    last_physical_.reset();
  } else {
    setStatus(StatusProperty::Ok, "Physical Docking Topic",
              msg->latched ? QString("latched at %1 s").arg(msg->latch_time, 0, 'f', 2)
                           : QString("not latched, %1 contact points, %2 contact episodes")
                                 .arg(static_cast<int>(msg->contact_points.size()))
                                 .arg(msg->contact_episodes));
    last_physical_ = msg;
  }
  updateGeometry();
}

void DockingDisplay::pathCallback(int index, const nav_msgs::Path::ConstPtr& msg) {
  const std::string error = pathError(*msg);
  if (!error.empty()) {
    setStatus(StatusProperty::Error, kPathName[index],
              QString::fromStdString("Invalid path: " + error));
    last_path_[index].reset();
  } else {
    setStatus(StatusProperty::Ok, kPathName[index],
              QString("%1 poses").arg(static_cast<int>(msg->poses.size())));
    last_path_[index] = msg;
  }
  updateGeometry();
}

DockingColours DockingDisplay::colours() const {
  DockingColours c;
  c.auv = toRgba(auv_colour_->getColor(), 1.0f);
  c.ds = toRgba(ds_colour_->getColor(), 1.0f);
  c.violated = toRgba(violated_colour_->getColor(), 1.0f);
  c.docked = toRgba(docked_colour_->getColor(), 1.0f);
  return c;
}

bool DockingDisplay::dockedShown() const {
  if (!last_status_) return false;
  return showDocked(last_status_->docked, last_status_->docked_once, latch_docked_->getBool());
}

void DockingDisplay::updateGeometry() {
  if (!pyramids_[0]) return;  // not initialised yet
  const bool have_fov = static_cast<bool>(last_fov_) && show_pyramids_->getBool();
  for (int v = 0; v < 2; ++v) {
    pyramids_[v]->setVisible(have_fov);
    if (!have_fov) continue;
    const VehicleFovPyramid& m = v == 0 ? last_fov_->auv : last_fov_->ds;
    pyramids_[v]->setGeometry(pyramidFromMsg(m, pyramid_depth_->getFloat()), close_base_->getBool(),
                              show_normals_->getBool() ? normal_length_->getFloat() : 0.0,
                              line_width_->getFloat());
  }
  for (int i = 0; i < kNumPaths; ++i) {
    const bool show = static_cast<bool>(last_path_[i]) && show_path_[i]->getBool();
    paths_[i]->setVisible(show);
    if (show) paths_[i]->setPoints(pathPoints(*last_path_[i]), path_width_->getFloat());
  }
  const bool show_physical = static_cast<bool>(last_physical_) && show_physical_->getBool();
  physical_->setVisible(show_physical);
  if (show_physical) physical_->setGeometry(*last_physical_, contact_size_->getFloat());
  updateAppearance();
}

void DockingDisplay::updateAppearance() {
  if (!pyramids_[0]) return;
  const DockingColours c = colours();
  const bool docked = dockedShown();
  const float alpha = alpha_->getFloat();
  if (last_fov_) {
    for (int v = 0; v < 2; ++v) {
      const VehicleFovPyramid& m = v == 0 ? last_fov_->auv : last_fov_->ds;
      const bool enabled = v == 0 ? last_fov_->auv_fov_enabled : last_fov_->ds_fov_enabled;
      const float factor = (dim_disabled_->getBool() && !enabled) ? kDisabledAlpha : 1.0f;
      const FovColourState state = fovColourState(m.violated, docked);
      pyramids_[v]->setColours(pyramidColour(c, kVehicleId[v], state, alpha * factor),
                               pyramidColour(c, kVehicleId[v], state, factor));
    }
  }
  for (int i = 0; i < kNumPaths; ++i) paths_[i]->setColour(toRgba(path_colour_[i]->getColor(), 1.0f));
  const float vehicle_alpha = vehicle_alpha_->getFloat();
  for (int v = 0; v < 2; ++v) {
    vehicles_[v]->setHullColour(connectorColour(c, kVehicleId[v], false, vehicle_alpha));
    vehicles_[v]->setConnectorColour(connectorColour(c, kVehicleId[v], docked, vehicle_alpha));
  }
  if (last_physical_) {
    const Rgba contact = toRgba(contact_colour_->getColor(), 1.0f);
    const bool latched = last_physical_->latched;
    const bool touching = !last_physical_->contact_points.empty();
    physical_->setColours(receptacleColour(c, contact, latched, touching, false, vehicle_alpha),
                          receptacleColour(c, contact, latched, touching, true, vehicle_alpha),
                          contact);
  }
}

bool DockingDisplay::frameToFixed(const std::string& frame, const QString& status_name,
                                  Ogre::Vector3* position, Ogre::Quaternion* orientation) {
  std::string error;
  if (context_->getFrameManager()->getTransform(frame, ros::Time(), *position, *orientation)) {
    deleteStatus(status_name);
    return true;
  }
  context_->getFrameManager()->transformHasProblems(frame, ros::Time(), error);
  setStatus(StatusProperty::Warn, status_name,
            QString::fromStdString("No transform from [" + frame + "] to [" + fixed_frame_.toStdString() +
                                   "]" + (error.empty() ? "" : ": " + error)));
  return false;
}

void DockingDisplay::updateVehicles() {
  Ogre::Vector3 p;
  Ogre::Quaternion q;
  for (int v = 0; v < 2; ++v) {
    const bool hull = show_vehicles_->getBool() &&
                      frameToFixed(body_frame_[v]->getFrameStd(),
                                   QString(kVehicleName[v]) + " Body Frame", &p, &q);
    if (hull) vehicles_[v]->setHullPose(p, q);
    vehicles_[v]->setHullVisible(hull);
    const bool connector = show_connectors_->getBool() &&
                           frameToFixed(connector_frame_[v]->getFrameStd(),
                                        QString(kVehicleName[v]) + " Connector Frame", &p, &q);
    if (connector) vehicles_[v]->setConnectorPose(p, q);
    vehicles_[v]->setConnectorVisible(connector);
  }
  if (!show_vehicles_->getBool()) {
    for (int v = 0; v < 2; ++v) deleteStatus(QString(kVehicleName[v]) + " Body Frame");
  }
  if (!show_connectors_->getBool()) {
    for (int v = 0; v < 2; ++v) deleteStatus(QString(kVehicleName[v]) + " Connector Frame");
  }
}

void DockingDisplay::update(float /*wall_dt*/, float /*ros_dt*/) {
  Ogre::Vector3 p;
  Ogre::Quaternion q;
  if (last_fov_ && frameToFixed(last_fov_->header.frame_id, "FOV Frame", &p, &q)) {
    for (auto& pyramid : pyramids_) pyramid->setFramePose(p, q);
  }
  for (int i = 0; i < kNumPaths; ++i) {
    if (last_path_[i] && !last_path_[i]->poses.empty() &&
        frameToFixed(last_path_[i]->header.frame_id, QString(kPathName[i]) + " Frame", &p, &q)) {
      paths_[i]->setFramePose(p, q);
    }
  }
  if (last_physical_ && frameToFixed(last_physical_->header.frame_id, "Physical Docking Frame", &p, &q)) {
    physical_->setFramePose(p, q);
  }
  updateVehicles();
}

void DockingDisplay::clearVisuals() {
  for (auto& p : pyramids_) p.reset();
  for (auto& p : paths_) p.reset();
  for (auto& v : vehicles_) v.reset();
  physical_.reset();
}

}  // namespace rviz_plugin
}  // namespace auv_docking

PLUGINLIB_EXPORT_CLASS(auv_docking::rviz_plugin::DockingDisplay, rviz::Display)
