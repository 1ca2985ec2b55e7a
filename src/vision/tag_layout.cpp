#include "auv_docking/vision/tag_layout.h"

namespace auv_docking {

const TagSpec* TagLayout::find(int id) const {
  for (const TagSpec& tag : tags) {
    if (tag.id == id) return &tag;
  }
  return nullptr;
}

std::array<Vec3, 4> tagCornersInTag(double size) {
  const double h = 0.5 * size;
  // Bitmap columns along +y, rows along −z (tag_layout.h); libapriltag's corners are the tag
  // coordinates (−1, 1), (1, 1), (1, −1), (−1, −1), x along the columns and y along the rows.
  return {Vec3(0.0, -h, -h), Vec3(0.0, h, -h), Vec3(0.0, h, h), Vec3(0.0, -h, h)};
}

std::array<Vec3, 4> tagCornersInDs(const TagSpec& tag) {
  std::array<Vec3, 4> corners = tagCornersInTag(tag.size);
  const Mat3 R = tag.pose_in_ds.R();
  for (Vec3& c : corners) c = tag.pose_in_ds.p + R * c;
  return corners;
}

}  // namespace auv_docking
