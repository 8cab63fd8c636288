// Static mask and region of interest.
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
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

std::string frame_mask_path(const std::string& dir, const std::string& frame_path) {
  const std::string name = core::file_name(frame_path);
  const std::string stem = name.substr(0, name.rfind('.'));
  const std::string base = dir.empty() || dir.back() == '/' ? dir : dir + "/";
  std::string path = base + name;
  for (const char* ext : {".png", ".tif", ".tiff", ".bmp"}) {
    if (core::file_exists(path) && !core::is_directory(path)) return path;
    path = base + stem + ext;
  }
  if (core::file_exists(path) && !core::is_directory(path)) return path;
  throw InputError("frame '" + name + "' has no mask in piv.mask.frame_masks_dir '" + dir + "': add '" +
                   base + name + "' (or " + stem +
                   ".png/.tif/.bmp; black = excluded) or leave frame_masks_dir empty");
}

std::vector<std::uint8_t> load_frame_mask(const std::string& dir, const std::string& frame_path, int width,
                                          int height) {
  const std::string path = frame_mask_path(dir, frame_path);
  const core::ImageF img = load_image(path);
  if (img.width != width || img.height != height) {
    std::ostringstream os;
    os << "frame mask '" << path << "' is " << img.width << "x" << img.height << " but the frames are "
       << width << "x" << height << ": make it the frames' size";
    throw InputError(os.str());
  }
  std::vector<std::uint8_t> ex(img.data.size());
  for (std::size_t k = 0; k < ex.size(); ++k) ex[k] = img.data[k] == 0.0f;
  return ex;
}

double noise_sigma(const core::ImageF& image) {
  if (image.width < 3 || image.height < 3) return 0.0;
  // N = [1 -2 1; -2 4 -2; 1 -2 1] removes every local plane and quadratic;
  // on white noise of sigma its response has std 6 sigma, and the median of
  // a Gaussian's magnitude is 0.6745 of its std. Every 2nd pixel suffices.
  const int w = image.width;
  std::vector<float> r;
  r.reserve(std::size_t(image.width) * image.height / 4 + 1);
  for (int i = 1; i + 1 < image.height; i += 2) {
    const float* a = image.data.data() + std::size_t(i - 1) * w;
    const float* b = a + w;
    const float* c = b + w;
    for (int j = 1; j + 1 < w; j += 2) {
      const float v = a[j - 1] - 2 * a[j] + a[j + 1] - 2 * (b[j - 1] - 2 * b[j] + b[j + 1]) + c[j - 1] -
                      2 * c[j] + c[j + 1];
      r.push_back(std::abs(v));
    }
  }
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return r[r.size() / 2] / (6.0 * 0.6745);
}

namespace {
// The automatic masks' thresholds are on the 8-bit scale. Images with values
// above 255 are on the scale of the smallest bit depth that holds their top
// value (a 12-bit camera in a 16-bit file: 4095 / 255), not necessarily 16
// bits: the factor from the one to the other.
double eight_bit_scale(float top) {
  return top > 255.0f ? (std::exp2(std::ceil(std::log2(double(top) + 1.0))) - 1.0) / 255.0 : 1.0;
}
}  // namespace

std::size_t add_auto_mask(const MaskOptions& o, const core::ImageF& a, const core::ImageF& b, Mask& m) {
  const int w = m.width, h = m.height;
  if (m.excluded.empty()) m.excluded.assign(std::size_t(w) * h, 0);
  float top = 0.0f;
  for (const core::ImageF* im : {&a, &b})
    for (float v : im->data) top = std::max(top, v);
  const double scale = eight_bit_scale(top);
  const cv::Size box(o.auto_box_px, o.auto_box_px);
  const bool mean_range =
      o.auto_mean_range.size() == 2 && (o.auto_mean_range[0] > 0.0 || o.auto_mean_range[1] < 255.0);
  const double lo = mean_range ? o.auto_mean_range[0] * scale : 0.0,
               hi = mean_range ? o.auto_mean_range[1] * scale : 0.0;
  cv::Mat out = cv::Mat::zeros(h, w, CV_8U);
  for (const core::ImageF* im : {&a, &b}) {
    const cv::Mat img(h, w, CV_32F, const_cast<float*>(im->data.data()));
    double min_std = o.auto_min_std * scale;
    if (o.auto_noise_factor > 0.0) min_std = std::max(min_std, o.auto_noise_factor * noise_sigma(*im));
    cv::Mat mean, sq, sat;
    cv::boxFilter(img, mean, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
    cv::boxFilter(img.mul(img), sq, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
    const bool saturation = o.auto_saturated_fraction < 1.0;
    if (saturation) {
      cv::Mat at_top;
      cv::compare(img, top, at_top, cv::CMP_GE);
      at_top.convertTo(at_top, CV_32F, 1.0 / 255.0);
      cv::boxFilter(at_top, sat, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
    }
    const float t2 = static_cast<float>(min_std * min_std);
    for (int r = m.roi_y0; r < m.roi_y1; ++r) {
      const float* mr = mean.ptr<float>(r);
      const float* qr = sq.ptr<float>(r);
      const float* sr = saturation ? sat.ptr<float>(r) : nullptr;
      std::uint8_t* orow = out.ptr<std::uint8_t>(r);
      for (int c = m.roi_x0; c < m.roi_x1; ++c) {
        const float var = qr[c] - mr[c] * mr[c];
        bool ex = var < t2;
        if (sr && sr[c] > o.auto_saturated_fraction) ex = true;
        if (mean_range && (mr[c] < lo || mr[c] > hi)) ex = true;
        if (ex) orow[c] = 1;
      }
    }
  }
  std::size_t count = 0;
  for (int r = 0; r < h; ++r) {
    const std::uint8_t* orow = out.ptr<std::uint8_t>(r);
    std::uint8_t* e = &m.excluded[std::size_t(r) * w];
    for (int c = 0; c < w; ++c) {
      e[c] = e[c] || orow[c];
      count += e[c];
    }
  }
  return count;
}

void require_static_frames(int frames) {
  if (frames < 3)
    throw InputError("mask.auto_static needs a sequence of at least 3 frames (" + std::to_string(frames) +
                     " given): a pair cannot tell material at rest from a static wall; switch it off or "
                     "analyse the folder");
}

std::vector<std::uint8_t> static_mask(const MaskOptions& o, int frames,
                                      const std::function<core::ImageF(int)>& frame, int width, int height) {
  require_static_frames(frames);
  const int k = std::min(frames, o.auto_static_frames);
  const std::size_t n = std::size_t(width) * height;
  // Welford's running mean and sum of squared deviations per pixel, in
  // float (8 bytes per pixel): the frames are read one at a time.
  std::vector<float> mean(n, 0.0f), m2(n, 0.0f);
  std::vector<double> noise;
  float top = 0.0f;
  for (int i = 0; i < k; ++i) {
    const int f = static_cast<int>(std::lround(double(i) * (frames - 1) / (k - 1)));
    const core::ImageF im = frame(f);
    noise.push_back(noise_sigma(im));
    const float inv = 1.0f / float(i + 1);
    for (std::size_t q = 0; q < n; ++q) {
      const float x = im.data[q], d = x - mean[q];
      mean[q] += d * inv;
      m2[q] += d * (x - mean[q]);
      top = std::max(top, x);
    }
  }
  std::nth_element(noise.begin(), noise.begin() + noise.size() / 2, noise.end());
  const double scale = eight_bit_scale(top);
  const double limit =
      std::max(o.auto_static_factor * noise[noise.size() / 2], o.auto_static_min_std * scale);
  const float m2_limit = static_cast<float>(limit * limit * (k - 1));
  // A pixel that changes keeps its whole box: static = no changing pixel
  // within auto_box_px (the box dilation of the changing ones, inverted).
  cv::Mat changing(height, width, CV_8U);
  for (int r = 0; r < height; ++r) {
    std::uint8_t* row = changing.ptr<std::uint8_t>(r);
    for (int c = 0; c < width; ++c) row[c] = m2[std::size_t(r) * width + c] > m2_limit ? 1 : 0;
  }
  cv::dilate(changing, changing,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(o.auto_box_px, o.auto_box_px)));
  std::vector<std::uint8_t> ex(n);
  for (int r = 0; r < height; ++r) {
    const std::uint8_t* row = changing.ptr<std::uint8_t>(r);
    for (int c = 0; c < width; ++c) ex[std::size_t(r) * width + c] = row[c] ? 0 : 1;
  }
  return ex;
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
