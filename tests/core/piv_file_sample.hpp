// A small PIV file's header and pairs (3 x 2 nodes, frames a, b, c), shared by
// the core tests that need a PIV file.
#pragma once

#include "shearlab/core/piv_file.hpp"

namespace shearlab::test {

using core::PivHeader;
using core::PivPair;

inline PivHeader header() {
  PivHeader h;
  h.x_px = {7.5, 15.5, 23.5};
  h.y_px = {7.5, 15.5};
  h.frame_files = {"a.png", "b.png", "c.png"};
  h.image_width_px = 32;
  h.image_height_px = 24;
  h.calibration.mm_per_px = 0.1;
  h.config_json = R"({"k":1})";
  return h;
}
inline PivPair pair(int a) {
  PivPair p;
  p.frame_a = a;
  p.frame_b = a + 1;
  p.file_a = "f" + std::to_string(a);
  p.file_b = "f" + std::to_string(a + 1);
  p.field.x = header().x_px;
  p.field.y = header().y_px;
  p.field.allocate();
  p.field.u[4] = 1.25 + a;
  p.field.valid[2] = 0;
  p.field.extra["peak_ratio"].assign(6, 2.0);
  return p;
}

}  // namespace shearlab::test
