#include "auv_docking/vision/tag_family.h"

#include <stdexcept>

#include <cstdint>

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

namespace auv_docking {

TagFamily::TagFamily(const std::string& name) : name_(name) {
  if (name != "tag36h11")
    throw std::invalid_argument("tag family: only 'tag36h11' is supported, got '" + name + "'");
  family_ = tag36h11_create();
}

TagFamily::~TagFamily() { tag36h11_destroy(family_); }

int TagFamily::codes() const { return static_cast<int>(family_->ncodes); }
int TagFamily::totalWidth() const { return family_->total_width; }
int TagFamily::widthAtBorder() const { return family_->width_at_border; }

cv::Mat TagFamily::bitmap(int id) const {
  if (id < 0 || id >= codes())
    throw std::out_of_range("tag id " + std::to_string(id) + " is not in " + name_ + " (0.." +
                            std::to_string(codes() - 1) + ")");
  // From the family's code table, laid out as libapriltag lays out its own tags: a one-cell white
  // ring around the black border (inside it for a reversed border), then each set bit of the code
  // (most significant first) a white cell at (bit_x, bit_y) inside the border.
  const int n = totalWidth();
  cv::Mat out(n, n, CV_8UC1, cv::Scalar(0));
  const int ring = family_->width_at_border + (family_->reversed_border ? 0 : 2);
  const int ring_start = (n - ring) / 2;
  const int ring_end = ring_start + ring - 1;
  for (int i = ring_start; i <= ring_end; ++i) {
    out.at<uint8_t>(ring_start, i) = out.at<uint8_t>(ring_end, i) = 255;
    out.at<uint8_t>(i, ring_start) = out.at<uint8_t>(i, ring_end) = 255;
  }
  const int border_start = (n - family_->width_at_border) / 2;
  const uint64_t code = family_->codes[id];
  for (uint32_t i = 0; i < family_->nbits; ++i) {
    if (code & (uint64_t{1} << (family_->nbits - i - 1)))
      out.at<uint8_t>(family_->bit_y[i] + border_start, family_->bit_x[i] + border_start) = 255;
  }
  return out;
}

}  // namespace auv_docking
