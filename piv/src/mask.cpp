// Static mask and region of interest.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/piv/piv.hpp"

namespace shearlab::piv {

Mask build_mask(const MaskOptions& o, int width, int height) {
  Mask m;
  m.width = width;
  m.height = height;
  m.roi_x1 = width;
  m.roi_y1 = height;
  if (!o.roi_px.empty()) {
    if (o.roi_px.size() != 4 || o.roi_px[2] > width || o.roi_px[3] > height || o.roi_px[0] < 0 ||
        o.roi_px[1] < 0 || o.roi_px[2] <= o.roi_px[0] || o.roi_px[3] <= o.roi_px[1]) {
      std::ostringstream os;
      os << "piv.mask.roi_px does not fit the " << width << "x" << height
         << " image: use [x0, y0, x1, y1] with 0 <= x0 < x1 <= " << width
         << " and 0 <= y0 < y1 <= " << height;
      throw ConfigError(os.str());
    }
    m.roi_x0 = o.roi_px[0];
    m.roi_y0 = o.roi_px[1];
    m.roi_x1 = o.roi_px[2];
    m.roi_y1 = o.roi_px[3];
  }
  if (o.image.empty() && o.polygons.empty()) return m;
  cv::Mat ex = cv::Mat::zeros(height, width, CV_8U);
  if (!o.image.empty()) {
    core::ImageF img = load_image(o.image);  // InputError names the file
    if (img.width != width || img.height != height) {
      std::ostringstream os;
      os << "mask image '" << o.image << "' is " << img.width << "x" << img.height << " but the frames are "
         << width << "x" << height << ": make it the frames' size";
      throw InputError(os.str());
    }
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c)
        if (img.at(r, c) == 0.0f) ex.at<std::uint8_t>(r, c) = 1;
  }
  for (const auto& poly : o.polygons) {
    // fillPoly works on pixel centres at integer coordinates, as our axes;
    // 8 fractional bits keep sub-pixel vertices.
    std::vector<cv::Point> pts;
    for (const auto& p : poly)
      pts.emplace_back(static_cast<int>(std::lround(p[0] * 256)), static_cast<int>(std::lround(p[1] * 256)));
    std::vector<std::vector<cv::Point>> polys{pts};
    cv::fillPoly(ex, polys, cv::Scalar(1), cv::LINE_8, 8);
  }
  m.excluded.assign(static_cast<std::size_t>(width) * height, 0);
  for (int r = 0; r < height; ++r) {
    const std::uint8_t* p = ex.ptr<std::uint8_t>(r);
    std::copy(p, p + width, &m.excluded[static_cast<std::size_t>(r) * width]);
  }
  return m;
}

Grid make_grid(int window, int step, const Mask& mask) {
  Grid g;
  g.window = window;
  g.step = step;
  g.x0 = mask.roi_x0;
  g.y0 = mask.roi_y0;
  const int w = mask.roi_x1 - mask.roi_x0, h = mask.roi_y1 - mask.roi_y0;
  g.nx = w >= window ? (w - window) / step + 1 : 0;
  g.ny = h >= window ? (h - window) / step + 1 : 0;
  return g;
}

}  // namespace shearlab::piv
