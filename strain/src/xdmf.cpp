// The XDMF sidecar of a strain file (docs/hdf5_schema.md, "XDMF sidecars").
#include "shearlab/core/xdmf.hpp"

#include <cmath>

#include "shearlab/core/fs.hpp"
#include "shearlab/strain/output.hpp"

namespace shearlab::strain {

void write_strain_xdmf(const std::string& h5_path, const std::string& published) {
  const auto f = core::H5File::open(h5_path);
  core::XdmfRectSpec spec;
  std::vector<double> time_mid;
  if (f.exists("/series/time_mid_s")) time_mid = f.read_double("/series/time_mid_s");
  if (f.exists("/pairs"))
    for (const auto& name : f.list("/pairs")) {
      const std::string g = "/pairs/" + name;
      const std::size_t index = std::stoul(name);
      // Time: the pair's midpoint in s when the frame interval is known, else
      // its frame_a index.
      const double t = index < time_mid.size() && std::isfinite(time_mid[index])
                           ? time_mid[index]
                           : static_cast<double>(f.attr_int(g, "frame_a"));
      spec.series.push_back({"pair_" + name, t, {{g, ""}}});
    }
  core::XdmfRectGrid mean{
      "mean", std::numeric_limits<double>::quiet_NaN(), {{"/mean", ""}, {"/shear_zone", ""}}};
  if (f.exists("/shear_zone"))
    for (const auto& level : f.list("/shear_zone"))
      if (!f.is_dataset("/shear_zone/" + level)) mean.groups.push_back({"/shear_zone/" + level, level + "_"});
  spec.statics.push_back(mean);
  const std::string out = published.empty() ? h5_path : published;
  core::write_rect_xdmf(h5_path, core::xdmf_sidecar_path(out), spec, core::file_name(out));
}

}  // namespace shearlab::strain
