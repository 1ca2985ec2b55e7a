#include "auv_docking/rviz/docking_visuals.h"

#include <OgreManualObject.h>
#include <OgreMaterialManager.h>
#include <OgreSceneManager.h>
#include <OgreSceneNode.h>
#include <OgreTechnique.h>
#include <rviz/ogre_helpers/arrow.h>
#include <rviz/ogre_helpers/billboard_line.h>
#include <rviz/ogre_helpers/shape.h>

#include <atomic>

namespace auv_docking {
namespace rviz_plugin {

namespace {

Ogre::Vector3 ogre(const Vec3& v) {
  return Ogre::Vector3(static_cast<float>(v.x()), static_cast<float>(v.y()),
                       static_cast<float>(v.z()));
}

Ogre::ColourValue ogre(const Rgba& c) { return Ogre::ColourValue(c.r, c.g, c.b, c.a); }

std::string uniqueName(const std::string& stem) {
  static std::atomic<unsigned> counter{0};
  return "auv_docking_" + stem + "_" + std::to_string(counter++);
}

// The Ogre cylinder is along its y axis; the connector is drawn along its frame's x axis.
const Ogre::Quaternion kCylinderYToX(Ogre::Radian(-Ogre::Math::HALF_PI), Ogre::Vector3::UNIT_Z);

}  // namespace

void setNodePose(Ogre::SceneNode* node, const Ogre::Vector3& position,
                 const Ogre::Quaternion& orientation) {
  node->setPosition(position);
  node->setOrientation(orientation);
}

// --- FovPyramidVisual -------------------------------------------------------------------------

FovPyramidVisual::FovPyramidVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent_node)
    : scene_manager_(scene_manager), node_(parent_node->createChildSceneNode()) {
  material_name_ = uniqueName("fov_material");
  material_ = Ogre::MaterialManager::getSingleton().create(
      material_name_, Ogre::ResourceGroupManager::DEFAULT_RESOURCE_GROUP_NAME);
  material_->setReceiveShadows(false);
  Ogre::Technique* technique = material_->getTechnique(0);
  // Unlit: the faces show exactly their colour, blended by alpha; both sides are drawn so the
  // inside of the pyramid is visible from within.
  technique->setLightingEnabled(false);
  technique->setCullingMode(Ogre::CULL_NONE);
  faces_ = scene_manager_->createManualObject(uniqueName("fov_faces"));
  faces_->setDynamic(true);
  node_->attachObject(faces_);
  outline_ = std::make_unique<rviz::BillboardLine>(scene_manager_, node_);
}

FovPyramidVisual::~FovPyramidVisual() {
  arrows_.clear();
  outline_.reset();
  node_->detachAllObjects();
  scene_manager_->destroyManualObject(faces_);
  Ogre::MaterialManager::getSingleton().remove(material_);
  scene_manager_->destroySceneNode(node_);
}

void FovPyramidVisual::setGeometry(const PyramidGeometry& pyramid, bool with_base,
                                   double normal_length, double outline_width) {
  triangles_ = pyramidTriangles(pyramid, with_base);
  rebuildFaces();

  const auto lines = pyramidOutline(pyramid);
  outline_->clear();
  outline_->setNumLines(static_cast<uint32_t>(lines.size()));
  outline_->setMaxPointsPerLine(5);
  outline_->setLineWidth(static_cast<float>(outline_width));
  for (size_t i = 0; i < lines.size(); ++i) {
    if (i > 0) outline_->newLine();
    for (const Vec3& p : lines[i]) outline_->addPoint(ogre(p), ogre(outline_colour_));
  }

  arrow_geometry_.clear();
  if (normal_length > 0.0) {
    for (const ArrowGeometry& a : normalArrows(pyramid, normal_length)) arrow_geometry_.push_back(a);
  }
  while (arrows_.size() < arrow_geometry_.size()) {
    arrows_.push_back(std::make_unique<rviz::Arrow>(scene_manager_, node_));
  }
  arrows_.resize(arrow_geometry_.size());
  for (size_t i = 0; i < arrows_.size(); ++i) {
    const ArrowGeometry& a = arrow_geometry_[i];
    const float len = static_cast<float>(a.length);
    // 75 % shaft, 25 % head, diameters in proportion (rviz's arrow look).
    arrows_[i]->set(0.75f * len, 0.06f * len, 0.25f * len, 0.15f * len);
    arrows_[i]->setPosition(ogre(a.start));
    arrows_[i]->setDirection(ogre(a.direction));
    arrows_[i]->setColor(ogre(outline_colour_));
  }
}

void FovPyramidVisual::setColours(const Rgba& face, const Rgba& outline) {
  face_colour_ = face;
  outline_colour_ = outline;
  Ogre::Technique* technique = material_->getTechnique(0);
  if (face.a < 0.9998f) {
    technique->setSceneBlending(Ogre::SBT_TRANSPARENT_ALPHA);
    technique->setDepthWriteEnabled(false);
  } else {
    technique->setSceneBlending(Ogre::SBT_REPLACE);
    technique->setDepthWriteEnabled(true);
  }
  rebuildFaces();
  outline_->setColor(outline.r, outline.g, outline.b, outline.a);
  for (auto& arrow : arrows_) arrow->setColor(ogre(outline));
}

void FovPyramidVisual::rebuildFaces() {
  faces_->clear();
  if (triangles_.empty()) return;
  faces_->estimateVertexCount(3 * triangles_.size());
  faces_->begin(material_name_, Ogre::RenderOperation::OT_TRIANGLE_LIST,
                Ogre::ResourceGroupManager::DEFAULT_RESOURCE_GROUP_NAME);
  const Ogre::ColourValue c = ogre(face_colour_);
  for (const Triangle& t : triangles_) {
    const Ogre::Vector3 n = ogre((t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]).normalized());
    for (const Vec3& v : t.v) {
      faces_->position(ogre(v));
      faces_->normal(n);
      faces_->colour(c);
    }
  }
  faces_->end();
}

void FovPyramidVisual::setFramePose(const Ogre::Vector3& position,
                                    const Ogre::Quaternion& orientation) {
  setNodePose(node_, position, orientation);
}

void FovPyramidVisual::setVisible(bool visible) { node_->setVisible(visible); }

// --- PathVisual -------------------------------------------------------------------------------

PathVisual::PathVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent_node)
    : scene_manager_(scene_manager), node_(parent_node->createChildSceneNode()) {
  line_ = std::make_unique<rviz::BillboardLine>(scene_manager_, node_);
}

PathVisual::~PathVisual() {
  line_.reset();
  scene_manager_->destroySceneNode(node_);
}

void PathVisual::setPoints(const std::vector<Vec3>& points, double width) {
  points_ = points;
  width_ = width;
  line_->clear();
  if (points_.size() < 2) return;
  line_->setNumLines(1);
  line_->setMaxPointsPerLine(static_cast<uint32_t>(points_.size()));
  line_->setLineWidth(static_cast<float>(width_));
  for (const Vec3& p : points_) line_->addPoint(ogre(p), ogre(colour_));
}

void PathVisual::setColour(const Rgba& colour) {
  colour_ = colour;
  line_->setColor(colour.r, colour.g, colour.b, colour.a);
}

void PathVisual::setFramePose(const Ogre::Vector3& position, const Ogre::Quaternion& orientation) {
  setNodePose(node_, position, orientation);
}

void PathVisual::setVisible(bool visible) { node_->setVisible(visible); }

// --- VehicleVisual ----------------------------------------------------------------------------

VehicleVisual::VehicleVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent_node)
    : scene_manager_(scene_manager),
      hull_node_(parent_node->createChildSceneNode()),
      connector_node_(parent_node->createChildSceneNode()) {
  hull_ = std::make_unique<rviz::Shape>(rviz::Shape::Cube, scene_manager_, hull_node_);
  connector_ = std::make_unique<rviz::Shape>(rviz::Shape::Cylinder, scene_manager_, connector_node_);
  connector_->setOrientation(kCylinderYToX);
}

VehicleVisual::~VehicleVisual() {
  hull_.reset();
  connector_.reset();
  scene_manager_->destroySceneNode(hull_node_);
  scene_manager_->destroySceneNode(connector_node_);
}

void VehicleVisual::setSizes(const Vec3& hull_size, double connector_diameter,
                             double connector_length) {
  hull_->setScale(ogre(hull_size));
  // Cylinder scale is (diameter, length, diameter) in its own (y-axis) frame.
  connector_->setScale(Ogre::Vector3(static_cast<float>(connector_diameter),
                                     static_cast<float>(connector_length),
                                     static_cast<float>(connector_diameter)));
}

void VehicleVisual::setHullColour(const Rgba& c) { hull_->setColor(c.r, c.g, c.b, c.a); }

void VehicleVisual::setConnectorColour(const Rgba& c) { connector_->setColor(c.r, c.g, c.b, c.a); }

void VehicleVisual::setHullPose(const Ogre::Vector3& position, const Ogre::Quaternion& orientation) {
  setNodePose(hull_node_, position, orientation);
}

void VehicleVisual::setConnectorPose(const Ogre::Vector3& position,
                                     const Ogre::Quaternion& orientation) {
  setNodePose(connector_node_, position, orientation);
}

void VehicleVisual::setHullVisible(bool visible) { hull_node_->setVisible(visible); }

void VehicleVisual::setConnectorVisible(bool visible) { connector_node_->setVisible(visible); }

PhysicalDockingVisual::PhysicalDockingVisual(Ogre::SceneManager* scene_manager,
                                             Ogre::SceneNode* parent_node)
    : scene_manager_(scene_manager), node_(parent_node->createChildSceneNode()) {
  probe_.push_back(std::make_unique<rviz::Shape>(rviz::Shape::Cylinder, scene_manager_, node_));
  probe_.push_back(std::make_unique<rviz::Shape>(rviz::Shape::Sphere, scene_manager_, node_));
  probe_.push_back(std::make_unique<rviz::Shape>(rviz::Shape::Sphere, scene_manager_, node_));
}

PhysicalDockingVisual::~PhysicalDockingVisual() {
  boxes_.clear();
  probe_.clear();
  contacts_.clear();
  scene_manager_->destroySceneNode(node_);
}

void PhysicalDockingVisual::setGeometry(const PhysicalDocking& m, double contact_size) {
  auto vec = [](double x, double y, double z) { return Vec3(x, y, z); };
  boxes_.resize(m.receptacle_boxes.size());
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    if (!boxes_[i]) boxes_[i] = std::make_unique<rviz::Shape>(rviz::Shape::Cube, scene_manager_, node_);
    const geometry_msgs::Pose& b = m.receptacle_boxes[i];
    const geometry_msgs::Vector3& size = m.receptacle_box_sizes[i];
    boxes_[i]->setPosition(ogre(vec(b.position.x, b.position.y, b.position.z)));
    boxes_[i]->setOrientation(Ogre::Quaternion(static_cast<float>(b.orientation.w),
                                               static_cast<float>(b.orientation.x),
                                               static_cast<float>(b.orientation.y),
                                               static_cast<float>(b.orientation.z)));
    boxes_[i]->setScale(ogre(vec(size.x, size.y, size.z)));
  }
  const Vec3 a = vec(m.probe_start.x, m.probe_start.y, m.probe_start.z);
  const Vec3 b = vec(m.probe_end.x, m.probe_end.y, m.probe_end.z);
  // rviz's cylinder lies along its own y axis, scale (diameter, length, diameter).
  const SegmentPose seg = segmentPose(a, b, Vec3::UnitY());
  const float d = static_cast<float>(2.0 * m.probe_radius);
  probe_[0]->setPosition(ogre(seg.center));
  probe_[0]->setOrientation(Ogre::Quaternion(static_cast<float>(seg.orientation.w()),
                                             static_cast<float>(seg.orientation.x()),
                                             static_cast<float>(seg.orientation.y()),
                                             static_cast<float>(seg.orientation.z())));
  probe_[0]->setScale(Ogre::Vector3(d, static_cast<float>(seg.length), d));
  probe_[1]->setPosition(ogre(a));
  probe_[2]->setPosition(ogre(b));
  for (int k = 1; k < 3; ++k) probe_[k]->setScale(Ogre::Vector3(d, d, d));
  contacts_.resize(m.contact_points.size());
  for (std::size_t i = 0; i < contacts_.size(); ++i) {
    if (!contacts_[i]) contacts_[i] = std::make_unique<rviz::Shape>(rviz::Shape::Sphere, scene_manager_, node_);
    const geometry_msgs::Point& p = m.contact_points[i];
    contacts_[i]->setPosition(ogre(vec(p.x, p.y, p.z)));
    const float c = static_cast<float>(contact_size);
    contacts_[i]->setScale(Ogre::Vector3(c, c, c));
  }
  setColours(receptacle_colour_, probe_colour_, contact_colour_);
}

void PhysicalDockingVisual::setColours(const Rgba& receptacle, const Rgba& probe, const Rgba& contacts) {
  receptacle_colour_ = receptacle;
  probe_colour_ = probe;
  contact_colour_ = contacts;
  for (auto& b : boxes_) b->setColor(receptacle.r, receptacle.g, receptacle.b, receptacle.a);
  for (auto& p : probe_) p->setColor(probe.r, probe.g, probe.b, probe.a);
  for (auto& c : contacts_) c->setColor(contacts.r, contacts.g, contacts.b, contacts.a);
}

void PhysicalDockingVisual::setFramePose(const Ogre::Vector3& position,
                                         const Ogre::Quaternion& orientation) {
  setNodePose(node_, position, orientation);
}

void PhysicalDockingVisual::setVisible(bool visible) { node_->setVisible(visible); }

}  // namespace rviz_plugin
}  // namespace auv_docking
