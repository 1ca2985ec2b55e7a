#pragma once
// An AprilTag family from libapriltag (Debian libapriltag-dev): the codes the detector decodes and
// the bitmaps the simulator's camera draws, both from the library's own family tables.
#include <string>

#include <opencv2/core.hpp>

struct apriltag_family;

namespace auv_docking {

class TagFamily {
 public:
  /** The family of this libapriltag name. Throws std::invalid_argument for a family the package
   *  does not support (only "tag36h11"). */
  explicit TagFamily(const std::string& name);
  ~TagFamily();
  TagFamily(const TagFamily&) = delete;
  TagFamily& operator=(const TagFamily&) = delete;

  const std::string& name() const { return name_; }
  /** Number of codes (valid ids are 0 .. codes() − 1). */
  int codes() const;
  /** Cells across the printed tag, white border included (10 for 36h11). */
  int totalWidth() const;
  /** Cells across the black square whose corners the detector finds (8 for 36h11). */
  int widthAtBorder() const;
  /** The printed tag of this id, totalWidth() square cells of 0 (black) or 255 (white), row 0 at
   *  the top (CV_8UC1), built from the family's code table. Throws std::out_of_range for a bad
   *  id. */
  cv::Mat bitmap(int id) const;
  /** The library's family, for apriltag_detector_add_family. */
  apriltag_family* raw() const { return family_; }

 private:
  std::string name_;
  apriltag_family* family_ = nullptr;
};

}  // namespace auv_docking
