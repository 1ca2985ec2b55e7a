#pragma once
// Ogre scene objects of the docking display (thesis Figs. 6.1, 6.2). A visual owns only scene
// nodes and Ogre objects; the display owns properties, subscriptions and TF. All geometry comes
// from fov_geometry.h, in the frame of the visual's scene node.
#include <OgreMaterial.h>
#include <OgreQuaternion.h>
#include <rviz/ogre_helpers/ogre_vector.h>

#include <memory>
#include <string>
#include <vector>

#include "auv_docking/rviz/fov_geometry.h"

namespace Ogre {
class ManualObject;
class SceneManager;
class SceneNode;
}  // namespace Ogre

namespace rviz {
class Arrow;
class BillboardLine;
class Shape;
}  // namespace rviz

namespace auv_docking {
namespace rviz_plugin {

/** Pose of a visual's frame in the fixed frame. */
void setNodePose(Ogre::SceneNode* node, const Ogre::Vector3& position,
                 const Ogre::Quaternion& orientation);

/** One FOV pyramid: translucent faces (a ManualObject), an opaque outline and, optionally, the
 *  four plane-normal arrows (Fig. 6.1). */
class FovPyramidVisual {
 public:
  FovPyramidVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent_node);
  ~FovPyramidVisual();
  FovPyramidVisual(const FovPyramidVisual&) = delete;
  FovPyramidVisual& operator=(const FovPyramidVisual&) = delete;

  /** New geometry. `with_base` closes the pyramid with its base; `normal_length` ≤ 0 hides the
   *  normal arrows. `outline_width` is the outline's width [m]. */
  void setGeometry(const PyramidGeometry& pyramid, bool with_base, double normal_length,
                   double outline_width);
  /** Face colour (its alpha is the translucency) and outline/arrow colour. */
  void setColours(const Rgba& face, const Rgba& outline);
  void setFramePose(const Ogre::Vector3& position, const Ogre::Quaternion& orientation);
  void setVisible(bool visible);

 private:
  void rebuildFaces();

  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* node_;
  Ogre::ManualObject* faces_ = nullptr;
  Ogre::MaterialPtr material_;
  std::string material_name_;
  std::unique_ptr<rviz::BillboardLine> outline_;
  std::vector<std::unique_ptr<rviz::Arrow>> arrows_;
  std::vector<Triangle> triangles_;
  std::vector<ArrowGeometry> arrow_geometry_;
  Rgba face_colour_;
  Rgba outline_colour_;
};

/** A predicted path as a line strip (Fig. 6.2). */
class PathVisual {
 public:
  PathVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent_node);
  ~PathVisual();
  PathVisual(const PathVisual&) = delete;
  PathVisual& operator=(const PathVisual&) = delete;

  void setPoints(const std::vector<Vec3>& points, double width);
  void setColour(const Rgba& colour);
  void setFramePose(const Ogre::Vector3& position, const Ogre::Quaternion& orientation);
  void setVisible(bool visible);

 private:
  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* node_;
  std::unique_ptr<rviz::BillboardLine> line_;
  std::vector<Vec3> points_;
  double width_ = 0.02;
  Rgba colour_;
};

/** A vehicle drawn as in Fig. 6.2: a box for the hull and a cylinder for its connector, each at
 *  the pose of its own TF frame. */
class VehicleVisual {
 public:
  VehicleVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent_node);
  ~VehicleVisual();
  VehicleVisual(const VehicleVisual&) = delete;
  VehicleVisual& operator=(const VehicleVisual&) = delete;

  /** Hull box size (x, y, z) [m]; connector cylinder diameter and length (along the connector
   *  frame's x) [m]. */
  void setSizes(const Vec3& hull_size, double connector_diameter, double connector_length);
  void setHullColour(const Rgba& colour);
  void setConnectorColour(const Rgba& colour);
  void setHullPose(const Ogre::Vector3& position, const Ogre::Quaternion& orientation);
  void setConnectorPose(const Ogre::Vector3& position, const Ogre::Quaternion& orientation);
  void setHullVisible(bool visible);
  void setConnectorVisible(bool visible);

 private:
  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* hull_node_;
  Ogre::SceneNode* connector_node_;
  std::unique_ptr<rviz::Shape> hull_;
  std::unique_ptr<rviz::Shape> connector_;
};

/** Physical docking (auv_docking/PhysicalDocking): the DS's funnel staves and seat as boxes, the
 *  AUV's probe as a cylinder with rounded ends, and the contact points as small spheres, all given
 *  in the message's frame (the visual's node is posed at that frame). */
class PhysicalDockingVisual {
 public:
  PhysicalDockingVisual(Ogre::SceneManager* scene_manager, Ogre::SceneNode* parent_node);
  ~PhysicalDockingVisual();
  PhysicalDockingVisual(const PhysicalDockingVisual&) = delete;
  PhysicalDockingVisual& operator=(const PhysicalDockingVisual&) = delete;

  /** New shapes from a valid message (physicalDockingError(msg) == ""); contact spheres of
   *  diameter `contact_size` [m]. */
  void setGeometry(const PhysicalDocking& msg, double contact_size);
  void setColours(const Rgba& receptacle, const Rgba& probe, const Rgba& contacts);
  void setFramePose(const Ogre::Vector3& position, const Ogre::Quaternion& orientation);
  void setVisible(bool visible);

 private:
  Ogre::SceneManager* scene_manager_;
  Ogre::SceneNode* node_;
  std::vector<std::unique_ptr<rviz::Shape>> boxes_;
  std::vector<std::unique_ptr<rviz::Shape>> probe_;  // cylinder, then the two end spheres
  std::vector<std::unique_ptr<rviz::Shape>> contacts_;
  Rgba receptacle_colour_, probe_colour_, contact_colour_;
};

}  // namespace rviz_plugin
}  // namespace auv_docking
