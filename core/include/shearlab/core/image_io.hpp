// Writing grey images (PNG or TIFF, 8 or 16 bit) and the one filter every
// image maker needs (Gaussian blur), shared by the synthetic image generator
// and the DEM's camera renders. Reading images is piv's (piv/image.hpp).
#pragma once

#include <string>

#include "shearlab/core/field.hpp"

namespace shearlab::core {

/// An image encoded as PNG or TIFF (from path's extension) at bit_depth 8 or
/// 16; values are rounded and clipped to [0, full scale]. Throws OutputError
/// for another depth or extension.
std::string encode_image(const std::string& path, const ImageF& image, int bit_depth);

/// Writes encode_image() to path atomically (write_bytes_atomic). Throws
/// OutputError if it cannot be written.
void write_image(const std::string& path, const ImageF& image, int bit_depth);

/// Blurs in place with a Gaussian of standard deviation sigma_px (kernel
/// reach 4 sigma, edges reflected); sigma_px <= 0 leaves the image as it is.
void gaussian_blur(ImageF& image, double sigma_px);

}  // namespace shearlab::core
