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

namespace {

std::string describe_format(const cv::Mat& m) {
  const int depth = m.depth();
  const bool is_float = depth == CV_32F || depth == CV_64F || depth == CV_16F;
  const bool is_signed = depth == CV_8S || depth == CV_16S || depth == CV_32S;
  const int bits = static_cast<int>(8 * m.elemSize1());
  const int ch = m.channels();
  return std::to_string(bits) + "-bit " +
         (is_float    ? "float "
          : is_signed ? "signed "
                      : "") +
         (ch == 1   ? "grey"
          : ch == 3 ? "RGB"
          : ch == 4 ? "RGBA"
                    : std::to_string(ch) + "-channel");
}

// Float pixels in [0, 1] on the 8-bit scale; anything else refused, since a
// float image has no agreed full scale.
void scale_float(cv::Mat& m, const std::string& path, const std::string& format) {
  const int depth = m.depth();
  if (depth != CV_32F && depth != CV_64F && depth != CV_16F) return;
  cv::Mat f;
  m.convertTo(f, CV_32F);
  double lo = 0, hi = 0;
  const bool finite = cv::checkRange(f, true, nullptr, -1e30, 1e30);
  if (finite) cv::minMaxLoc(f.reshape(1), &lo, &hi);
  if (!finite || lo < 0.0 || hi > 1.0) {
    char range[64];
    std::snprintf(range, sizeof range, "[%.4g, %.4g]", lo, hi);
    throw InputError(
        "image '" + path + "' is " + format + " with " +
        (finite ? "values in " + std::string(range) : std::string("NaN or infinite values")) +
        ": shearlab reads float images in [0, 1] (0 black, 1 white); convert it to 8 or 16 bits");
  }
  f.convertTo(m, CV_32F, 255.0);
}

}  // namespace

void check_same_format(const std::string& ref_format, const std::string& ref_path, const std::string& format,
                       const std::string& path) {
  if (format == ref_format) return;
  throw InputError("image '" + path + "' is " + format + " but '" + ref_path + "' is " + ref_format +
                   ": all frames must have one bit depth and type (convert them alike)");
}

core::ImageF load_image(const std::string& path, std::string* format) {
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
  const std::string fmt = describe_format(m);
  if (format) *format = fmt;
  scale_float(m, path, fmt);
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
