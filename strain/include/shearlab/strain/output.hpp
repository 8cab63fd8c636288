// Writing strain results: CSV for one field, the HDF5 file "shearlab.strain"
// (docs/hdf5_schema.md) for a sequence or a field, and PNG maps.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/piv_file.hpp"
#include "shearlab/strain/options.hpp"
#include "shearlab/strain/shear_zone.hpp"
#include "shearlab/strain/strain.hpp"

namespace shearlab::strain {

inline constexpr const char* kStrainSchema = "shearlab.strain";
inline constexpr int kStrainSchemaVersion = 1;

/// Column names of the per-node CSV, in order.
std::vector<std::string> csv_columns();

/// One row per node (grid order: y outer, x inner): x, y, exx, eyy, exy, e1,
/// e2, theta1_deg, zel1_deg, zel2_deg, dudy, dudx, dvdx, dvdy, volumetric,
/// max_shear, rotation_deg, dominant_zel_deg, dominant_zel_shear,
/// zone_level (largest shear-zone level p, in %, whose region holds the node;
/// 0 if none), valid. Written atomically.
void write_strain_csv(const std::string& path, const StrainField& s, const ShearZones& zones);

/// What the HDF5 root records besides stamp_root().
struct StrainFileInfo {
  std::string source_file;
  std::string source_kind;  ///< "piv", "csv" or "dem_wall_truth" (a DEM run's wall view)
  std::string length_unit;  ///< unit of the grid
  double mm_per_unit = 0;   ///< 0 = uncalibrated
  double bead_diameter_mm = 0;
  double frame_interval_s = 0;
  StrainSummary summary;
};

/// Writes a strain file: header at create(), pairs one by one, then the
/// time-averaged result; the file appears at its final path only at commit().
class StrainFileWriter {
 public:
  StrainFileWriter(const std::string& path, const std::string& config_json, const StrainOptions& options,
                   const StrainFileInfo& info, const std::vector<double>& x, const std::vector<double>& y);
  ~StrainFileWriter();
  /// /pairs/NNNNNN: the pair's maps as float32 [ny, nx].
  void write_pair(std::size_t index, std::int64_t frame_a, std::int64_t frame_b, const StrainField& s);
  /// /series, /mean and /shear_zone (for one CSV field: series empty).
  void write_result(const StrainField& mean, const std::vector<double>& dvxdy, const std::string& dvxdy_unit,
                    const ShearZones& zones, const SequenceResult* sequence);
  /// Updates the root summary attributes, closes and renames into place,
  /// then writes the XDMF sidecar (write_strain_xdmf).
  void commit(const StrainSummary& summary);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The XDMF sidecar of a strain file, core::xdmf_sidecar_path(h5_path)
/// ("name.xdmf" beside "name.h5"), written atomically: a temporal collection
/// "pairs" (one 2-D grid per /pairs/NNNNNN, time = the pair's midpoint in s,
/// or its frame_a index without a frame interval) with every map and `valid`
/// as node attributes, and a grid "mean" with /mean, /shear_zone/abs_dvxdy
/// and the level masks (attributes `pPP_mask`).
/// Read from h5_path; published ("" = h5_path) is the name the file is
/// published under, which the sidecar is named after and references.
void write_strain_xdmf(const std::string& h5_path, const std::string& published = "");

/// Zone width of one level in every unit known: grid unit, mm, b_d.
struct WidthReport {
  double level = 0, mean_width = 0, mean_width_mm = kNaN, mean_width_bd = kNaN;
  /// Across the band: mean_width x cos(band angle), in the same three units.
  double mean_width_normal = 0, mean_width_normal_mm = kNaN, mean_width_normal_bd = kNaN;
  std::size_t truncated = 0;
};
std::vector<WidthReport> width_report(const ShearZones& z, double mm_per_unit, double bead_diameter_mm);

/// Maps into dir, each as .png and .svg: shear_zone (|dVx/dy| with the
/// threshold regions and the dominant ZELs), e1, e2, volumetric (diverging
/// colours about 0) and max_shear (sequential from 0). Axes in bead
/// diameters when calibrated, else in the grid unit. Returns the paths
/// written.
std::vector<std::string> write_maps(const std::string& dir, const StrainField& s,
                                    const std::string& dvxdy_unit, const ShearZones& zones,
                                    const StrainOptions& options, double mm_per_unit, int zel_rx, int zel_ry,
                                    const std::string& title_suffix);

}  // namespace shearlab::strain
