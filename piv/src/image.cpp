// Image reading and preprocessing (OpenCV).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/piv/piv.hpp"

namespace shearlab::piv {

namespace {
core::ImageF from_mat(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  core::ImageF img(f.cols, f.rows);
  for (int r = 0; r < f.rows; ++r) {
    const float* p = f.ptr<float>(r);
    std::copy(p, p + f.cols, &img.data[static_cast<std::size_t>(r) * f.cols]);
  }
  return img;
}

cv::Mat to_mat(const core::ImageF& img) {
  cv::Mat m(img.height, img.width, CV_32F);
  for (int r = 0; r < img.height; ++r)
    std::copy(&img.data[static_cast<std::size_t>(r) * img.width],
              &img.data[static_cast<std::size_t>(r) * img.width] + img.width, m.ptr<float>(r));
  return m;
}
}  // namespace

core::ImageF load_image(const std::string& path) {
  if (!core::file_exists(path)) throw InputError("image '" + path + "' does not exist: check the path");
  if (core::is_directory(path)) throw InputError("'" + path + "' is a folder, not an image");
  cv::Mat m;
  {
    // OpenCV and the codec libraries (libpng, libtiff, libjpeg) print their
    // own complaints about a damaged file straight to stderr; the one-line
    // InputError below says it instead, so stderr is muted while decoding.
    // Decoding is serialised by the lock (a small part of the work).
    static std::mutex decode_mutex;
    std::lock_guard<std::mutex> lock(decode_mutex);
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    std::fflush(stderr);
    const int saved = dup(2);
    const int null_fd = open("/dev/null", O_WRONLY);
    if (saved >= 0 && null_fd >= 0) dup2(null_fd, 2);
    if (null_fd >= 0) close(null_fd);
    try {
      m = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    } catch (const cv::Exception&) {
      m.release();
    }
    std::fflush(stderr);
    if (saved >= 0) {
      dup2(saved, 2);
      close(saved);
    }
  }
  if (m.empty())
    throw InputError("cannot read image '" + path +
                     "': not a readable TIFF/PNG/BMP/JPEG or the file is truncated");
  if (m.channels() == 3) {
    cv::Mat g;
    cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
    m = g;
  } else if (m.channels() == 4) {
    cv::Mat g;
    cv::cvtColor(m, g, cv::COLOR_BGRA2GRAY);
    m = g;
  } else if (m.channels() != 1) {
    throw InputError("image '" + path + "' has " + std::to_string(m.channels()) +
                     " channels: shearlab reads grey, RGB or RGBA images");
  }
  return from_mat(m);
}

namespace detail {

core::ImageF preprocess(const core::ImageF& image, const PreprocessOptions& o) {
  if (!o.clahe && o.highpass_sigma_px <= 0.0 && o.intensity_cap_sigma <= 0.0) return image;
  cv::Mat m = to_mat(image);
  if (o.clahe) {
    // CLAHE works on integer images: stretch to 16 bits, equalise, back.
    double lo, hi;
    cv::minMaxLoc(m, &lo, &hi);
    if (hi > lo) {
      cv::Mat u16;
      m.convertTo(u16, CV_16U, 65535.0 / (hi - lo), -lo * 65535.0 / (hi - lo));
      int tx = std::max(1, image.width / o.clahe_tile_px), ty = std::max(1, image.height / o.clahe_tile_px);
      auto clahe = cv::createCLAHE(o.clahe_clip_limit, cv::Size(tx, ty));
      cv::Mat eq;
      clahe->apply(u16, eq);
      // Back to the 8-bit scale, so thresholds in grey levels keep their meaning.
      eq.convertTo(m, CV_32F, 255.0 / 65535.0);
    }
  }
  if (o.highpass_sigma_px > 0.0) {
    cv::Mat blur;
    cv::GaussianBlur(m, blur, cv::Size(0, 0), o.highpass_sigma_px, o.highpass_sigma_px, cv::BORDER_REFLECT);
    m = m - blur;
    cv::max(m, 0.0, m);
  }
  if (o.intensity_cap_sigma > 0.0) {
    cv::Scalar mean, sd;
    cv::meanStdDev(m, mean, sd);
    cv::min(m, mean[0] + o.intensity_cap_sigma * sd[0], m);
  }
  return from_mat(m);
}

}  // namespace detail

}  // namespace shearlab::piv
