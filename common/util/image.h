// Image: an 8-bit RGB picture in HWC order (row-major, 3 bytes per pixel), the
// currency between task renderers and the world model's encoder.
#pragma once

#include <cstdint>
#include <vector>

namespace prism {

struct Image {
  int height = 0;
  int width = 0;
  std::vector<uint8_t> rgb;  // height * width * 3 bytes

  Image() = default;
  Image(int h, int w) : height(h), width(w), rgb(static_cast<size_t>(h) * w * 3, 0) {}
  uint8_t* pixel(int y, int x) { return rgb.data() + (static_cast<size_t>(y) * width + x) * 3; }
  const uint8_t* pixel(int y, int x) const { return rgb.data() + (static_cast<size_t>(y) * width + x) * 3; }
};

}  // namespace prism
