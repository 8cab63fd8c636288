// XDMF sidecars: the XML is built from the HDF5 file's own shapes and types.
#include "shearlab/core/xdmf.hpp"

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/piv_file.hpp"

namespace fs = std::filesystem;

namespace shearlab::core {

std::string xdmf_sidecar_path(const std::string& h5_path) {
  return fs::path(h5_path).replace_extension(".xdmf").string();
}

std::string xdmf_data_item(const H5File& f, const std::string& h5_name, const std::string& dataset) {
  const auto dims = f.dims(dataset);
  const auto type = f.element_type(dataset);
  std::ostringstream x;
  x << "<DataItem Dimensions=\"";
  for (std::size_t k = 0; k < dims.size(); ++k) x << (k ? " " : "") << dims[k];
  x << "\" NumberType=\"" << type.kind << "\" Precision=\"" << type.bytes << "\" Format=\"HDF\">" << h5_name
    << ":" << dataset << "</DataItem>";
  return x.str();
}

std::string xdmf_open() {
  return "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf "
         "Version=\"3.0\">\n<Domain>\n";
}
std::string xdmf_close() { return "</Domain>\n</Xdmf>\n"; }

namespace {

bool is_number(const H5File::ElementType& t) { return t.kind != "String" && t.kind != "Other"; }

void rect_grid(std::ostringstream& x, const H5File& f, const std::string& h5, const XdmfRectSpec& spec,
               const XdmfRectGrid& g) {
  const std::vector<std::size_t> shape = {f.dims(spec.y_dataset).at(0), f.dims(spec.x_dataset).at(0)};
  x << "<Grid Name=\"" << g.name << "\" GridType=\"Uniform\">\n";
  if (std::isfinite(g.time)) x << "<Time Value=\"" << g.time << "\"/>\n";
  x << "<Topology TopologyType=\"2DRectMesh\" Dimensions=\"" << shape[0] << " " << shape[1] << "\"/>\n"
    << "<Geometry GeometryType=\"VXVY\">\n"
    << xdmf_data_item(f, h5, spec.x_dataset) << "\n"
    << xdmf_data_item(f, h5, spec.y_dataset) << "\n</Geometry>\n";
  std::map<std::string, std::string> items;  // attribute name -> data item
  std::vector<std::string> order;
  for (const auto& ref : g.groups) {
    if (!f.exists(ref.group)) continue;
    for (const auto& member : f.list(ref.group)) {
      const std::string path = ref.group + "/" + member;
      if (!f.is_dataset(path) || f.dims(path) != shape || !is_number(f.element_type(path))) continue;
      const std::string name = ref.prefix + member;
      items[name] = xdmf_data_item(f, h5, path);
      order.push_back(name);
    }
  }
  for (const auto& name : order)
    x << "<Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << items[name] << "\n</Attribute>\n";
  // Two-component vectors joined from their scalars (XDMF function JOIN).
  for (const auto& v : spec.vectors) {
    if (!items.count(v[1]) || !items.count(v[2])) continue;
    x << "<Attribute Name=\"" << v[0] << "\" AttributeType=\"Vector\" Center=\"Node\">\n"
      << "<DataItem ItemType=\"Function\" Function=\"JOIN($0, $1)\" Dimensions=\"" << shape[0] << " "
      << shape[1] << " 2\">\n"
      << items[v[1]] << "\n"
      << items[v[2]] << "\n</DataItem>\n</Attribute>\n";
  }
  x << "</Grid>\n";
}

}  // namespace

void write_rect_xdmf(const std::string& h5_path, const std::string& xdmf_path, const XdmfRectSpec& spec,
                     const std::string& h5_name) {
  const auto f = H5File::open(h5_path);
  const std::string h5 = h5_name.empty() ? fs::path(h5_path).filename().string() : h5_name;
  std::ostringstream x;
  x << xdmf_open();
  if (!spec.series.empty()) {
    x << "<Grid Name=\"" << spec.collection_name
      << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto& g : spec.series) rect_grid(x, f, h5, spec, g);
    x << "</Grid>\n";
  }
  for (const auto& g : spec.statics) rect_grid(x, f, h5, spec, g);
  x << xdmf_close();
  write_text_atomic(xdmf_path, x.str());
}

void write_piv_xdmf(const std::string& h5_path, const std::string& published) {
  const auto f = H5File::open(h5_path);
  const double dt = f.has_attr("/", "frame_interval_s") ? f.attr_double("/", "frame_interval_s") : 0.0;
  XdmfRectSpec spec;
  spec.vectors = {{"displacement", "u", "v"},
                  {"velocity_mm_per_s", "vx_mm_per_s", "vy_mm_per_s"},
                  {"displacement_mm", "u_mm", "v_mm"},
                  {"velocity_norm", "vx_norm", "vy_norm"}};
  if (f.exists("/pairs"))
    for (const auto& name : f.list("/pairs")) {
      const std::string g = "/pairs/" + name;
      if (!f.has_attr(g, "complete") || f.attr_int(g, "complete") != 1) continue;
      const double frame_a = static_cast<double>(f.attr_int(g, "frame_a"));
      spec.series.push_back({"pair_" + name, dt > 0 ? frame_a * dt : frame_a, {{g, ""}}});
    }
  const std::string out = published.empty() ? h5_path : published;
  write_rect_xdmf(h5_path, xdmf_sidecar_path(out), spec, fs::path(out).filename().string());
}

}  // namespace shearlab::core
