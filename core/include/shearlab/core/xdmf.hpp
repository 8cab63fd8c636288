// XDMF sidecars (https://www.xdmf.org, "XDMF Model and Format"): small XML
// files beside an HDF5 file that tell ParaView and VisIt how its datasets
// form grids, so `paraview name.xdmf` opens a shearlab file directly. The XML
// only references datasets (relative file name : dataset path); every shape
// and type in it is read from the HDF5 file itself, so the sidecar always
// matches the file it describes. docs/hdf5_schema.md, "XDMF sidecars".
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "shearlab/core/hdf5.hpp"

namespace shearlab::core {

/// "dir/name.xdmf" for "dir/name.h5".
std::string xdmf_sidecar_path(const std::string& h5_path);

/// `<DataItem Dimensions=.. NumberType=.. Precision=.. Format="HDF">h5_name:dataset</DataItem>`
/// with the shape and element type read from f. Throws InputError if the
/// dataset is missing.
std::string xdmf_data_item(const H5File& f, const std::string& h5_name, const std::string& dataset);

/// The XML declaration and the opening `<Xdmf Version="3.0"><Domain>`, and
/// the matching close.
std::string xdmf_open();
std::string xdmf_close();

/// Datasets of one HDF5 group that become attributes of a grid: every
/// dataset of the grid's shape in `group`, named `prefix + dataset name`.
struct XdmfGroupRef {
  std::string group;
  std::string prefix;
};

/// One 2-D grid (XDMF 2DRectMesh with VXVY geometry) of node attributes.
struct XdmfRectGrid {
  std::string name;
  double time = std::numeric_limits<double>::quiet_NaN();  ///< NaN: no <Time>
  std::vector<XdmfGroupRef> groups;
};

/// Grids on one rectilinear grid of the file: `series` forms a temporal
/// collection (ParaView's time steps), `statics` are separate grids.
struct XdmfRectSpec {
  std::string x_dataset = "/grid/x";  ///< [nx] node x
  std::string y_dataset = "/grid/y";  ///< [ny] node y
  std::string collection_name = "pairs";
  std::vector<XdmfRectGrid> series;
  std::vector<XdmfRectGrid> statics;
  /// Vector attributes joined from two scalar attributes of the same grid:
  /// {vector name, x component, y component} (attribute names after prefix).
  std::vector<std::array<std::string, 3>> vectors;
};

/// Writes the sidecar of the (closed) HDF5 file h5_path to xdmf_path
/// atomically. Only datasets of shape [ny, nx] become attributes. The XML
/// references the file as h5_name ("" = h5_path's own file name): a sidecar
/// can be written from a temporary before the file is published under its
/// name, so a failure publishes neither.
void write_rect_xdmf(const std::string& h5_path, const std::string& xdmf_path, const XdmfRectSpec& spec,
                     const std::string& h5_name = "");

/// The sidecar of a PIV file (schema shearlab.piv): one grid per complete
/// pair in a temporal collection (time = frame_a x frame_interval_s, or
/// frame_a when the interval is not given), every per-pair channel as a node
/// attribute and the vector `displacement` = (u, v) (and `velocity_mm_per_s`
/// when calibrated). Read from h5_path, written to
/// xdmf_sidecar_path(published) referencing published's file name, where
/// published ("" = h5_path) is the name h5_path is about to be renamed to.
void write_piv_xdmf(const std::string& h5_path, const std::string& published = "");

}  // namespace shearlab::core
