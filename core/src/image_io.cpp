// Grey image encoding and blur (image_io.hpp).
#include "shearlab/core/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"

namespace shearlab::core {

std::string encode_image(const std::string& path, const ImageF& image, int bit_depth) {
  if (bit_depth != 8 && bit_depth != 16)
    throw OutputError("cannot write '" + path + "': bit depth " + std::to_string(bit_depth) +
                      " is not 8 or 16");
  const double top = bit_depth == 16 ? 65535.0 : 255.0;
  cv::Mat m(image.height, image.width, bit_depth == 16 ? CV_16UC1 : CV_8UC1);
  for (int i = 0; i < image.height; ++i)
    for (int j = 0; j < image.width; ++j) {
      double v = std::clamp(static_cast<double>(image.at(i, j)), 0.0, top);
      auto q = static_cast<unsigned>(v + 0.5);
      if (bit_depth == 16)
        m.at<std::uint16_t>(i, j) = static_cast<std::uint16_t>(q);
      else
        m.at<std::uint8_t>(i, j) = static_cast<std::uint8_t>(q);
    }
  // Encoded in memory and written by core's checked writer: libpng never
  // touches the disk, so a full disk is our one line, not its "Write Error".
  std::vector<unsigned char> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(extension_lower(path), m, bytes);
  } catch (const cv::Exception& e) {
    throw OutputError("cannot encode image '" + path + "': " + one_line(e.what()));
  }
  if (!ok || bytes.empty()) throw OutputError("cannot encode image '" + path + "': name it .png or .tif");
  return std::string(bytes.begin(), bytes.end());
}

void write_image(const std::string& path, const ImageF& image, int bit_depth) {
  write_bytes_atomic(path, encode_image(path, image, bit_depth));
}

void gaussian_blur(ImageF& image, double sigma_px) {
  if (sigma_px <= 0 || image.empty()) return;
  cv::Mat m(image.height, image.width, CV_32FC1, image.data.data());
  const int half = static_cast<int>(std::ceil(4 * sigma_px));
  cv::GaussianBlur(m, m, cv::Size(2 * half + 1, 2 * half + 1), sigma_px, sigma_px, cv::BORDER_REFLECT);
}

}  // namespace shearlab::core
