#pragma once
// The AprilTags on the docking station (docs/camera.md#tags): their family, ids, sizes and poses
// in the DS body frame, and the corners that the detector finds.
//
// A tag's frame: its centre at the origin, the printed face in the y-z plane, the face's normal
// (out of the printed side) along +x, like a vehicle's body frame. Seen from the front, the
// bitmap's columns run along +y (left to right) and its rows along −z (top to bottom). A tag
// with the identity attitude in the DS frame therefore faces along the DS's +x, toward an AUV at
// the docked pose.
#include <array>
#include <string>
#include <vector>

#include "auv_docking/model/kinematics.h"

namespace auv_docking {

struct TagSpec {
  /** Code index in the family. */
  int id = 0;
  /** Edge of the tag's black square, whose outer corners the detector finds [m]. The printed
   *  tag (with its white border) is larger: total_width / width_at_border times this (10/8 for
   *  36h11). */
  double size = 0.1;
  /** Tag frame in the DS body frame, η_tag^ds. */
  Pose pose_in_ds;
};

struct TagLayout {
  /** The family of every tag (libapriltag's name); the package supports "tag36h11". */
  std::string family = "tag36h11";
  std::vector<TagSpec> tags;
  /** The tag with this id, or null. */
  const TagSpec* find(int id) const;
};

/** The four corners of the black square in the tag frame, in libapriltag's detection order
 *  (bottom left, bottom right, top right, top left of the bitmap, as seen from the front). */
std::array<Vec3, 4> tagCornersInTag(double size);

/** The same corners in the DS frame. */
std::array<Vec3, 4> tagCornersInDs(const TagSpec& tag);

}  // namespace auv_docking
