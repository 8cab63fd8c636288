// `shearlab dem analyze`: reads a direct shear run's shear snapshots, runs
// the measures of analyze.hpp on each and writes analysis.h5 (+ XDMF),
// CSV tables and figures (docs/dem.md, "Micromechanics"; the schema in
// docs/hdf5_schema.md).
#include "shearlab/dem/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "analyze_figures.hpp"
#include "shearlab/core/csv.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/progress.hpp"
#include "shearlab/core/xdmf.hpp"
#include "shearlab/dem/analyze.hpp"

namespace shearlab::dem {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kPlatenWall = 11;     // /direct_shear wall_names: "11 platen"
constexpr int kHistogramBins = 41;  // odd: the slack links (F = 0) get a bin centred on 0

std::vector<Vec3> read_vec3(const core::H5File& f, const std::string& path, std::size_t n) {
  std::vector<std::size_t> dims;
  const auto v = f.read_double(path, &dims);
  if (dims.size() != 2 || dims[1] != 3 || dims[0] != n)
    throw InputError("'" + f.path() + "': " + path + " is not [" + std::to_string(n) + ", 3]");
  std::vector<Vec3> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
  return out;
}

State read_state(const core::H5File& f, const std::string& g) {
  State s;
  s.name = g.substr(g.rfind('/') + 1);
  s.step = f.attr_int(g, "step");
  s.time_s = f.attr_double(g, "time_s");
  if (f.has_attr(g, "shear_strain")) s.shear_strain = f.attr_double(g, "shear_strain");
  if (f.has_attr(g, "shear_displacement_m"))
    s.shear_displacement_m = f.attr_double(g, "shear_displacement_m");
  s.radius_m = f.read_double(g + "/radius");
  const std::size_t n = s.radius_m.size();
  s.position_m = read_vec3(f, g + "/position", n);
  s.rotation_rad = read_vec3(f, g + "/rotation", n);
  s.chain_id = f.read_int32(g + "/chain_id");
  s.chain_index = f.read_int32(g + "/chain_index");
  const std::string cg = g + "/contacts";
  if (!f.exists(cg))
    throw InputError("'" + f.path() + "': snapshot " + s.name +
                     " has no contact lists: run it again with output.contacts = true");
  const auto pair = f.read_int64(cg + "/pair");
  const auto kind = f.read_uint8(cg + "/kind");
  const std::size_t m = kind.size();
  const auto fn = read_vec3(f, cg + "/normal_force", m), ft = read_vec3(f, cg + "/tangential_force", m),
             br = read_vec3(f, cg + "/branch", m);
  if (pair.size() != 2 * m) throw InputError("'" + f.path() + "': " + cg + "/pair is not [M, 2]");
  for (std::size_t k = 0; k < m; ++k) {
    if (kind[k] > static_cast<std::uint8_t>(ContactKind::Wall))
      throw InputError("'" + f.path() + "': " + cg + "/kind holds " + std::to_string(kind[k]) +
                       " (0 frictional, 1 link, 2 wall expected)");
    s.add_interaction(static_cast<ContactKind>(kind[k]), pair[2 * k], pair[2 * k + 1],
                      {fn[k][0] + ft[k][0], fn[k][1] + ft[k][1], fn[k][2] + ft[k][2]}, br[k]);
  }
  const std::string bg = g + "/bends";
  if (f.exists(bg)) {
    const auto tri = f.read_int64(bg + "/triple");
    const auto ang = f.read_double(bg + "/angle");
    const auto mom = f.read_double(bg + "/moment");
    const auto force = f.read_double(bg + "/force");
    const std::size_t nb = ang.size();
    if (tri.size() != 3 * nb || force.size() != 9 * nb || mom.size() != nb)
      throw InputError("'" + f.path() + "': " + bg + " datasets disagree in length");
    for (std::size_t k = 0; k < nb; ++k) {
      BendRecord b;
      b.a = tri[3 * k];
      b.b = tri[3 * k + 1];
      b.c = tri[3 * k + 2];
      b.angle_deg = ang[k];
      b.moment_Nm = mom[k];
      for (int d = 0; d < 3; ++d) {
        b.force_a_N[d] = force[9 * k + d];
        b.force_b_N[d] = force[9 * k + 3 + d];
        b.force_c_N[d] = force[9 * k + 6 + d];
      }
      s.bends.push_back(b);
    }
  }
  return s;
}

/// The run's facts analyze needs.
struct Box {
  double L = 0, W = 0, region_z_min = 0, region_z_max = 0, H = 0;
  std::vector<double> series_strain, series_sigma;
};

Box read_box(const core::H5File& f) {
  if (!f.exists("/direct_shear"))
    throw InputError("'" + f.path() +
                     "' is not a direct shear run (no /direct_shear): dem analyze reads the output of "
                     "'shearlab dem run' on a \"scene\": \"direct_shear\" config");
  Box b;
  const std::string g = "/direct_shear";
  b.L = f.attr_double(g, "box_length_m");
  b.W = f.attr_double(g, "box_width_m");
  b.H = f.attr_double(g, "box_depth_m");
  b.region_z_min = f.attr_double(g, "region_z_min_m");
  b.region_z_max = f.attr_double(g, "region_z_max_m");
  if (f.exists(g + "/series")) {
    b.series_strain = f.read_table_column(g + "/series", "shear_strain");
    b.series_sigma = f.read_table_column(g + "/series", "normal_stress_Pa");
  }
  return b;
}

Region region_of(const core::H5File& f, const std::string& g, const Box& b, double delta,
                 const std::string& initiation) {
  std::array<double, 4> bounds;
  if (f.has_attr(g, "region_bounds_m")) {
    const auto v = f.attr_doubles(g, "region_bounds_m");
    if (v.size() != 4) throw InputError("'" + f.path() + "': " + g + " region_bounds_m is not 4 numbers");
    bounds = {v[0], v[1], v[2], v[3]};
  } else {  // older runs: the box frame (the lower half back at z = 0 after tapping)
    bounds = {std::max(0.0, delta), b.L + std::min(0.0, delta), b.region_z_min, b.region_z_max};
  }
  return deformation_region(bounds, b.W, delta, initiation);
}

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at) {
  if (x.empty() || !std::isfinite(at)) return kNaN;
  if (at <= x.front()) return y.front();
  if (at >= x.back()) return y.back();
  const auto it = std::upper_bound(x.begin(), x.end(), at);
  const std::size_t k = static_cast<std::size_t>(it - x.begin());
  const double t = (at - x[k - 1]) / (x[k] - x[k - 1]);
  return y[k - 1] + t * (y[k] - y[k - 1]);
}

/// One state's results, the rows of summary.csv and what the figures need.
struct Result {
  double strain = kNaN;
  std::string name;
  std::int64_t step = 0;
  Region region;
  LinkStatistics links_all, links_region;
  AlongProfile profile;
  RotationSymmetry rotation;
  ZncRelation znc;
  Persistence pers;
  double packing = kNaN, mean_znc_region = kNaN;
  RevStress whole;
  std::vector<RevStress> revs;
  double platen_stress_Pa = kNaN, series_stress_Pa = kNaN;
  std::size_t bends_acting = 0;
  VelocityProfile velocity;  ///< from the previous state (none for the first)
  Histogram hist;            ///< link forces in the region
};

double zz(const Tensor3& t) { return t[8]; }

void write_vec3(core::H5File& f, const std::string& path, const std::vector<Vec3>& v, const char* unit) {
  std::vector<double> flat;
  flat.reserve(3 * v.size());
  for (const auto& p : v) flat.insert(flat.end(), p.begin(), p.end());
  f.write(path, flat, {v.size(), 3});
  f.set_attr(path, "units", unit);
}

void write_tensors(core::H5File& f, const std::string& path, const std::vector<RevStress>& revs, int part) {
  std::vector<double> flat;
  for (const auto& r : revs) {
    const Tensor3& t = part < 0 ? r.total : r.part[static_cast<std::size_t>(part)];
    flat.insert(flat.end(), t.begin(), t.end());
  }
  f.write(path, flat, {revs.size(), 3, 3});
  f.set_attr(path, "units", "Pa");
}

Network network_of(const State& s) {
  Network n;
  for (const auto& c : s.frictional) {
    n.a.push_back(s.position_m[c.a]);
    n.b.push_back(s.position_m[c.b]);
    const double F =
        std::sqrt(c.force_N[0] * c.force_N[0] + c.force_N[1] * c.force_N[1] + c.force_N[2] * c.force_N[2]);
    n.force_N.push_back(F);  // frictional contacts push: compressive
    n.kind.push_back(0);
  }
  for (const auto& l : s.links) {
    n.a.push_back(s.position_m[l.a]);
    n.b.push_back(s.position_m[l.b]);
    n.force_N.push_back(l.force_N);
    n.kind.push_back(1);
  }
  return n;
}

void write_state(core::H5File& f, const State& s, const Result& r, const BeadMoments& w,
                 const std::vector<int>& z, const std::vector<double>& adj, const std::vector<double>& rot,
                 const Network& net, double radius_per_N) {
  const std::string g = "/states/" + s.name;
  f.create_group(g);
  // A dataset with its unit attribute.
  auto wu = [&f](const std::string& path, const auto& data, const char* unit) {
    f.write(path, data);
    f.set_attr(path, "units", unit);
  };
  f.set_attr(g, "step", r.step);
  f.set_attr(g, "time_s", s.time_s);
  f.set_attr(g, "shear_strain", r.strain);
  f.set_attr(g, "region_bounds_m",
             std::vector<double>{r.region.x_min_m, r.region.x_max_m, r.region.z_min_m, r.region.z_max_m});
  f.set_attr(g, "initiation_x_m", r.region.initiation_at_x_min ? r.region.x_min_m : r.region.x_max_m);
  // beads
  write_vec3(f, g + "/beads/position", s.position_m, "m");
  std::vector<std::int32_t> zi(z.begin(), z.end());
  f.write(g + "/beads/z_nc", zi);
  wu(g + "/beads/adjacent_link_force", adj, "N");
  wu(g + "/beads/rotation_since_shear", rot, "rad");
  std::vector<double> along(s.size(), kNaN), szz(s.size());
  std::vector<std::uint8_t> in(s.size(), 0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (r.region.contains(s.position_m[i])) {
      in[i] = 1;
      along[i] = r.region.along(s.position_m[i][0]);
    }
    double t = 0;
    for (int q = 0; q < kStressParts; ++q) t += w.w[i][q][8];
    szz[i] = t;
  }
  f.write(g + "/beads/along", along);
  f.set_attr(g + "/beads/along", "meaning", "L/L0 of beads in the deformation region, NaN elsewhere");
  f.write(g + "/beads/in_region", in);
  wu(g + "/beads/moment_zz", szz, "N m");
  f.set_attr(g + "/beads/moment_zz", "meaning", "zz of the bead's Love-Weber moment, all parts");
  // REVs
  const std::string rg = g + "/rev";
  std::vector<double> ra, lo, hi;
  std::vector<std::int64_t> nb;
  for (const auto& v : r.revs) {
    ra.push_back(v.along);
    lo.push_back(v.x_lo_m);
    hi.push_back(v.x_hi_m);
    nb.push_back(static_cast<std::int64_t>(v.beads));
  }
  f.write(rg + "/along", ra);
  wu(rg + "/x_lo", lo, "m");
  wu(rg + "/x_hi", hi, "m");
  f.write(rg + "/beads", nb);
  for (int q = 0; q < kStressParts; ++q)
    write_tensors(f, rg + "/" + stress_part_name(static_cast<StressPart>(q)), r.revs, q);
  write_tensors(f, rg + "/total", r.revs, -1);
  f.set_attr(rg, "sign", "compression positive");
  // profile
  const std::string pg = g + "/profile";
  f.write(pg + "/along_lo", r.profile.along_lo);
  f.write(pg + "/along_hi", r.profile.along_hi);
  auto sz = [](const std::vector<std::size_t>& v) { return std::vector<std::int64_t>(v.begin(), v.end()); };
  f.write(pg + "/links", sz(r.profile.links));
  f.write(pg + "/beads", sz(r.profile.beads));
  wu(pg + "/link_mean_force", r.profile.link_mean_N, "N");
  wu(pg + "/link_mean_tension", r.profile.link_mean_tensile_N, "N");
  f.write(pg + "/tensile_fraction", r.profile.tensile_fraction);
  wu(pg + "/rotation", r.profile.rotation_rad, "rad");
  wu(pg + "/rotation_y", r.profile.rotation_y_rad, "rad");
  f.write(pg + "/z_nc", r.profile.z_nc);
  // Z_nc relation
  const std::string zg = g + "/znc";
  f.write(zg + "/z_nc", std::vector<std::int32_t>(r.znc.z_nc.begin(), r.znc.z_nc.end()));
  f.write(zg + "/beads", sz(r.znc.beads));
  wu(zg + "/mean_adjacent_link_force", r.znc.mean_N, "N");
  wu(zg + "/std_adjacent_link_force", r.znc.std_N, "N");
  if (!r.pers.correlation.empty()) f.write(g + "/bond_correlation", r.pers.correlation);
  if (!r.hist.count.empty()) {
    const std::string hg = g + "/link_force_histogram";
    wu(hg + "/lo", r.hist.lo, "N");
    wu(hg + "/hi", r.hist.hi, "N");
    f.write(hg + "/count", sz(r.hist.count));
    wu(hg + "/pdf", r.hist.pdf, "1/N");
  }
  if (!r.velocity.z_m.empty()) {
    const std::string vg = g + "/velocity_profile";
    wu(vg + "/z", r.velocity.z_m, "m");
    f.write(vg + "/v", r.velocity.v);
    f.set_attr(vg + "/v", "meaning", "mean x displacement since the previous state / the lower half's");
    wu(vg + "/gradient", r.velocity.gradient_1_m, "1/m");
    f.write(vg + "/beads", sz(r.velocity.beads));
    f.set_attr(vg, "levels", r.velocity.levels);
    f.set_attr(vg, "width_m", r.velocity.width_m);
  }
  // network: one line per frictional contact and link
  const std::string ng = g + "/network";
  const std::size_t m = net.force_N.size();
  std::vector<Vec3> pts;
  pts.reserve(2 * m);
  std::vector<std::int64_t> lines(2 * m);
  std::vector<double> rad(m);
  for (std::size_t k = 0; k < m; ++k) {
    pts.push_back(net.a[k]);
    pts.push_back(net.b[k]);
    lines[2 * k] = static_cast<std::int64_t>(2 * k);
    lines[2 * k + 1] = static_cast<std::int64_t>(2 * k + 1);
    rad[k] = radius_per_N * std::abs(net.force_N[k]);
  }
  if (m > 0) {
    write_vec3(f, ng + "/points", pts, "m");
    f.write(ng + "/lines", lines, {m, 2});
    wu(ng + "/force", net.force_N, "N");
    f.set_attr(ng + "/force", "sign", "> 0 compressive, < 0 tensile");
    wu(ng + "/radius", rad, "m");
    f.write(ng + "/kind", net.kind);
    f.set_attr(ng + "/kind", "kind_names", "0 frictional contact, 1 link");
  }
}

void write_xmf(const std::string& h5_path, const std::string& xmf_path) {
  auto f = core::H5File::open(h5_path);
  const std::string h5 = core::file_name(h5_path);
  auto item = [&](const std::string& d) { return core::xdmf_data_item(f, h5, d) + "\n"; };
  auto attr = [&](const std::string& d, const std::string& name, const char* centre) {
    return "<Attribute Name=\"" + name + "\" AttributeType=\"Scalar\" Center=\"" + centre + "\">\n" +
           item(d) + "</Attribute>\n";
  };
  const auto states = f.list("/states");
  std::ostringstream x, net;
  x << core::xdmf_open() << "<Grid Name=\"beads\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : states) {
    const std::string g = "/states/" + s;
    const double t = f.attr_double(g, "shear_strain");
    x << "<Grid Name=\"" << s << "\" GridType=\"Uniform\">\n<Time Value=\"" << t
      << "\"/>\n<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << f.dims(g + "/beads/z_nc").at(0)
      << "\"/>\n<Geometry GeometryType=\"XYZ\">\n"
      << item(g + "/beads/position") << "</Geometry>\n";
    for (const char* v :
         {"z_nc", "adjacent_link_force", "rotation_since_shear", "along", "in_region", "moment_zz"})
      x << attr(g + "/beads/" + v, v, "Node");
    x << "</Grid>\n";
    if (!f.exists(g + "/network/lines")) continue;
    net << "<Grid Name=\"network_" << s << "\" GridType=\"Uniform\">\n<Time Value=\"" << t
        << "\"/>\n<Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" NumberOfElements=\""
        << f.dims(g + "/network/lines").at(0) << "\">\n"
        << item(g + "/network/lines") << "</Topology>\n<Geometry GeometryType=\"XYZ\">\n"
        << item(g + "/network/points") << "</Geometry>\n";
    for (const char* v : {"force", "radius", "kind"}) net << attr(g + "/network/" + v, v, "Cell");
    net << "</Grid>\n";
  }
  x << "</Grid>\n";
  if (!net.str().empty())
    x << "<Grid Name=\"network\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
      << net.str() << "</Grid>\n";
  x << core::xdmf_close();
  core::write_text_atomic(xmf_path, x.str());
}

/// "30" for 0.3: a level as a percentage in column names.
std::string level_name(double p) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", 100 * p);
  return b;
}

/// Units of table columns from their names' suffixes (_N, _Pa, _m, _rad,
/// _d bead diameters), "1" for counts and ratios.
std::vector<std::string> units_of(const std::vector<std::string>& names) {
  std::vector<std::string> u;
  auto ends = [](const std::string& s, const std::string& t) {
    return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
  };
  for (const auto& n : names)
    u.push_back(ends(n, "_N")     ? "N"
                : ends(n, "_Pa")  ? "Pa"
                : ends(n, "_m")   ? "m"
                : ends(n, "_rad") ? "rad"
                : ends(n, "_d")   ? "bead diameters"
                                  : "1");
  return u;
}

}  // namespace

void AnalyzeOptions::validate() const {
  auto bad = [](const std::string& what) { throw ConfigError(what); };
  if (!(rev_length_diameters > 0))
    bad("--rev-length-d must be > 0 bead diameters (got " + std::to_string(rev_length_diameters) + ")");
  if (!(rev_stride_diameters > 0))
    bad("--rev-stride-d must be > 0 bead diameters (got " + std::to_string(rev_stride_diameters) + ")");
  for (double v : rev_convergence_diameters)
    if (!(v > 0)) bad("REV convergence lengths must be > 0 bead diameters (got " + std::to_string(v) + ")");
  if (bins < 1 || bins > 1000) bad("--bins must be in [1, 1000] (got " + std::to_string(bins) + ")");
  if (!(velocity_bin_diameters > 0))
    bad("velocity profile bins must be > 0 bead diameters (got " + std::to_string(velocity_bin_diameters) +
        ")");
  for (double p : zone_levels)
    if (!(p > 0 && p <= 1)) bad("shear-zone levels must be in (0, 1] (got " + std::to_string(p) + ")");
  if (initiation != "moving" && initiation != "fixed")
    bad("--initiation must be 'moving' or 'fixed' (got '" + initiation + "')");
  if (!(network_slab_diameters >= 0))
    bad("--network-slab-d must be >= 0 bead diameters (got " + std::to_string(network_slab_diameters) + ")");
  if (!(network_radius_m_per_N >= 0))
    bad("--network-radius-per-N must be >= 0 m/N (got " + std::to_string(network_radius_m_per_N) + ")");
}

AnalyzeOutputs analyze_run(const std::string& run_h5, const std::string& out_dir, const AnalyzeOptions& o) {
  o.validate();
  core::require_input_file(run_h5, "a direct shear run (.h5)");
  auto f = core::H5File::open(run_h5);
  f.require_schema(kDemSchema, kDemSchemaVersion);
  const Box box = read_box(f);
  std::vector<std::string> snaps;
  if (f.exists("/snapshots"))
    for (const auto& s : f.list("/snapshots"))
      if (f.has_attr("/snapshots/" + s, "shear_strain")) snaps.push_back(s);
  if (snaps.empty())
    throw InputError("'" + run_h5 +
                     "' holds no shear snapshots (an unfinished run, or output.snapshot_every_strain "
                     "missing): finish the run (dem run --resume) first");
  std::sort(snaps.begin(), snaps.end(), [&](const std::string& a, const std::string& b) {
    return f.attr_int("/snapshots/" + a, "step") < f.attr_int("/snapshots/" + b, "step");
  });

  AnalyzeOutputs out;
  const std::string dir = out_dir.empty() ? "." : out_dir;
  out.h5 = dir + "/analysis.h5";
  out.xmf = dir + "/analysis.xmf";
  out.summary_csv = dir + "/summary.csv";
  const std::vector<std::string> csv_names = {"profiles.csv",
                                              "rev.csv",
                                              "znc.csv",
                                              "rev_convergence.csv",
                                              "bond_correlation.csv",
                                              "velocity_profiles.csv",
                                              "link_force_histogram.csv"};
  for (const auto& c : csv_names) out.csvs.push_back(dir + "/" + c);
  core::ensure_dir(dir);
  for (const auto& p : std::vector<std::string>{out.h5, out.xmf, out.summary_csv})
    core::guard_output(p, o.force);
  for (const auto& p : out.csvs) core::guard_output(p, o.force);
  core::guard_not_input(out.h5, {run_h5}, "-o");

  core::AtomicPath h5tmp(out.h5);
  auto h = core::H5File::create(h5tmp.temp());
  h.stamp_root("shearlab.dem.analysis", 1, "{}");
  h.set_attr("/", "source_file", run_h5);
  h.set_attr("/", "rev_length_diameters", o.rev_length_diameters);
  h.set_attr("/", "rev_stride_diameters", o.rev_stride_diameters);
  h.set_attr("/", "bins", o.bins);
  h.set_attr("/", "initiation", o.initiation);
  h.set_attr(
      "/", "initiation_meaning",
      o.initiation == "moving"
          ? "L/L0 = 0 at the moving (lower) half's trailing wall, the end its wall drives into the region"
          : "L/L0 = 0 at the fixed (upper) half's far wall");
  h.set_attr("/", "network_radius_m_per_N", o.network_radius_m_per_N);
  h.set_attr("/", "stress_sign", "compression positive (Love-Weber, per-bead partition)");
  h.create_group("/states");

  std::shared_ptr<State> ref, prev;  // the gamma = 0 state and the one before this
  BeadMoments prev_w;                // prev's moments (the terminal state's after the loop)
  std::vector<Result> results;
  core::Progress progress("analyze", static_cast<double>(snaps.size()), "states", !o.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  double bead_d = 0;
  for (const auto& sname : snaps) {
    const std::string g = "/snapshots/" + sname;
    auto s = std::make_shared<State>(read_state(f, g));
    if (bead_d == 0) {
      double rs = 0;
      for (double r : s->radius_m) rs += r;
      bead_d = 2 * rs / static_cast<double>(std::max<std::size_t>(1, s->size()));
    }
    Result r;
    r.name = s->name;
    r.step = s->step;
    r.strain = s->shear_strain;
    r.region = region_of(f, g, box, s->shear_displacement_m, o.initiation);
    const State* reference = ref ? ref.get() : s.get();
    BeadMoments w = bead_moments(*s);
    r.links_all = link_statistics(*s);
    r.links_region = link_statistics(*s, &r.region);
    r.hist = link_force_histogram(*s, &r.region, kHistogramBins);
    r.profile = along_profile(*s, r.region, o.bins, reference);
    r.rotation = rotation_symmetry(*s, r.region, reference);
    r.znc = znc_relation(*s, &r.region);
    r.pers = persistence(*s);
    r.packing = packing_fraction(*s, r.region);
    r.whole = region_stress(*s, w, r.region);
    r.revs = rev_stresses(*s, w, r.region, o.rev_length_diameters * bead_d, o.rev_stride_diameters * bead_d);
    r.bends_acting = s->bends.size();
    if (prev)
      r.velocity = velocity_profile(*prev, *s, r.region, o.velocity_bin_diameters * bead_d, o.zone_levels);
    else
      r.velocity.width_m.assign(o.zone_levels.size(), kNaN);
    const auto z = non_covalent_coordination(*s);
    double zs = 0;
    std::size_t zn = 0;
    for (std::size_t i = 0; i < s->size(); ++i)
      if (r.region.contains(s->position_m[i])) {
        zs += z[i];
        ++zn;
      }
    r.mean_znc_region = zn ? zs / static_cast<double>(zn) : kNaN;
    double fz = 0;
    for (const auto& c : s->walls)
      if (c.b == kPlatenWall) fz += c.force_N[2];
    const double area = (box.L - std::abs(s->shear_displacement_m)) * box.W;
    r.platen_stress_Pa = -fz / area;  // the platen pushes the beads down
    r.series_stress_Pa = interpolate(box.series_strain, box.series_sigma, r.strain);
    write_state(h, *s, r, w, z, adjacent_link_force(*s), rotation_since(*s, reference), network_of(*s),
                o.network_radius_m_per_N);
    results.push_back(std::move(r));
    if (!ref) ref = s;
    prev = s;
    prev_w = std::move(w);
    progress.advance();
  }
  progress.finish();
  out.states = results.size();
  out.seconds_per_state = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
                          static_cast<double>(results.size());
  const State& term = *prev;
  const Result& rterm = results.back();

  // REV size: the spread of the REV stresses along the terminal region
  // against the REV length (the choice of rev_length_diameters).
  core::CsvTable conv;
  conv.header = {"rev_length_d",          "revs",
                 "mean_total_zz_Pa",      "std_total_zz_Pa",
                 "mean_frictional_zz_Pa", "std_frictional_zz_Pa",
                 "mean_link_zz_Pa",       "std_link_zz_Pa",
                 "platen_stress_Pa"};
  conv.columns.assign(conv.header.size(), {});
  {
    const BeadMoments& w = prev_w;
    for (double ld : o.rev_convergence_diameters) {
      const auto revs = rev_stresses(term, w, rterm.region, ld * bead_d, o.rev_stride_diameters * bead_d);
      auto stats = [&](int part) {
        double m = 0, v = 0;
        for (const auto& q : revs) m += part < 0 ? zz(q.total) : zz(q.part[static_cast<std::size_t>(part)]);
        m /= static_cast<double>(revs.size());
        for (const auto& q : revs) {
          const double x = part < 0 ? zz(q.total) : zz(q.part[static_cast<std::size_t>(part)]);
          v += (x - m) * (x - m);
        }
        return std::pair<double, double>{
            m, revs.size() > 1 ? std::sqrt(v / static_cast<double>(revs.size() - 1)) : 0.0};
      };
      const auto t = stats(-1), fr = stats(0), lk = stats(1);
      const std::vector<double> row = {ld,
                                       static_cast<double>(revs.size()),
                                       t.first,
                                       t.second,
                                       fr.first,
                                       fr.second,
                                       lk.first,
                                       lk.second,
                                       rterm.platen_stress_Pa};
      for (std::size_t c = 0; c < row.size(); ++c) conv.columns[c].push_back(row[c]);
    }
  }

  // summary: one row per state
  core::CsvTable sum;
  sum.header = {"shear_strain",
                "step",
                "links",
                "link_mean_force_N",
                "link_mean_tension_N",
                "tensile_fraction",
                "region_links",
                "region_link_mean_force_N",
                "region_link_mean_tension_N",
                "region_tensile_fraction",
                "region_max_tension_N",
                "region_z_nc",
                "region_packing_fraction",
                "rotation_mean_rad",
                "rotation_centroid",
                "rotation_asymmetry",
                "persistence_length_m",
                "persistence_length_d",
                "bond_length_m",
                "bends_acting",
                "frictional_zz_Pa",
                "link_zz_Pa",
                "bending_zz_Pa",
                "wall_zz_Pa",
                "total_zz_Pa",
                "total_xz_Pa",
                "platen_stress_Pa",
                "series_normal_stress_Pa",
                "total_zz_over_platen"};
  for (double lev : o.zone_levels) sum.header.push_back("zone_width_" + level_name(lev) + "_d");
  sum.header.push_back("max_velocity_gradient_1_m");
  sum.columns.assign(sum.header.size(), {});
  for (const auto& r : results) {
    std::vector<double> row = {r.strain,
                               static_cast<double>(r.step),
                               static_cast<double>(r.links_all.links),
                               r.links_all.mean_N,
                               r.links_all.mean_tensile_N,
                               r.links_all.tensile_fraction,
                               static_cast<double>(r.links_region.links),
                               r.links_region.mean_N,
                               r.links_region.mean_tensile_N,
                               r.links_region.tensile_fraction,
                               r.links_region.max_tension_N,
                               r.mean_znc_region,
                               r.packing,
                               r.rotation.mean_rad,
                               r.rotation.centroid,
                               r.rotation.asymmetry,
                               r.pers.length_m,
                               r.pers.length_m / bead_d,
                               r.pers.bond_length_m,
                               static_cast<double>(r.bends_acting),
                               zz(r.whole.part[0]),
                               zz(r.whole.part[1]),
                               zz(r.whole.part[2]),
                               zz(r.whole.part[3]),
                               zz(r.whole.total),
                               r.whole.total[2],
                               r.platen_stress_Pa,
                               r.series_stress_Pa,
                               zz(r.whole.total) / r.platen_stress_Pa};
    for (double w : r.velocity.width_m) row.push_back(w / bead_d);
    row.push_back(r.velocity.max_gradient_1_m);
    for (std::size_t c = 0; c < row.size(); ++c) sum.columns[c].push_back(row[c]);
  }

  core::CsvTable prof, rev, znc, corr;
  prof.header = {"shear_strain",
                 "along_lo",
                 "along_hi",
                 "links",
                 "link_mean_force_N",
                 "link_mean_tension_N",
                 "tensile_fraction",
                 "beads",
                 "rotation_rad",
                 "rotation_y_rad",
                 "z_nc"};
  rev.header = {"shear_strain",     "along",      "x_lo_m",        "x_hi_m",     "beads",
                "frictional_zz_Pa", "link_zz_Pa", "bending_zz_Pa", "wall_zz_Pa", "total_zz_Pa",
                "total_xz_Pa",      "total_xx_Pa"};
  znc.header = {"shear_strain", "z_nc", "beads", "mean_adjacent_link_force_N", "std_adjacent_link_force_N"};
  corr.header = {"shear_strain", "s", "correlation"};
  core::CsvTable vel, hist;
  vel.header = {"shear_strain", "z_m", "beads", "v", "gradient_1_m"};
  hist.header = {"shear_strain", "lo_N", "hi_N", "count", "pdf_1_N"};
  for (auto* t : {&prof, &rev, &znc, &corr, &vel, &hist}) t->columns.assign(t->header.size(), {});
  auto push = [](core::CsvTable& t, const std::vector<double>& row) {
    for (std::size_t c = 0; c < row.size(); ++c) t.columns[c].push_back(row[c]);
  };
  for (const auto& r : results) {
    const auto& p = r.profile;
    for (std::size_t k = 0; k < p.along_lo.size(); ++k)
      push(prof, {r.strain, p.along_lo[k], p.along_hi[k], static_cast<double>(p.links[k]), p.link_mean_N[k],
                  p.link_mean_tensile_N[k], p.tensile_fraction[k], static_cast<double>(p.beads[k]),
                  p.rotation_rad[k], p.rotation_y_rad[k], p.z_nc[k]});
    for (const auto& v : r.revs)
      push(rev, {r.strain, v.along, v.x_lo_m, v.x_hi_m, static_cast<double>(v.beads), zz(v.part[0]),
                 zz(v.part[1]), zz(v.part[2]), zz(v.part[3]), zz(v.total), v.total[2], v.total[0]});
    for (std::size_t k = 0; k < r.znc.z_nc.size(); ++k)
      push(znc, {r.strain, static_cast<double>(r.znc.z_nc[k]), static_cast<double>(r.znc.beads[k]),
                 r.znc.mean_N[k], r.znc.std_N[k]});
    for (std::size_t k = 0; k < r.pers.correlation.size(); ++k)
      push(corr, {r.strain, static_cast<double>(k), r.pers.correlation[k]});
    for (std::size_t k = 0; k < r.hist.count.size(); ++k)
      push(hist, {r.strain, r.hist.lo[k], r.hist.hi[k], static_cast<double>(r.hist.count[k]), r.hist.pdf[k]});
    for (std::size_t k = 0; k < r.velocity.z_m.size(); ++k)
      push(vel, {r.strain, r.velocity.z_m[k], static_cast<double>(r.velocity.beads[k]), r.velocity.v[k],
                 r.velocity.gradient_1_m[k]});
  }
  h.write_table("/summary", sum.header, sum.columns, units_of(sum.header));
  h.write_table("/rev_convergence", conv.header, conv.columns, units_of(conv.header));
  h.close();
  h5tmp.commit();
  write_xmf(out.h5, out.xmf);
  core::write_csv(out.summary_csv, sum);
  // in the order of csv_names
  const std::vector<const core::CsvTable*> tables = {&prof, &rev, &znc, &conv, &corr, &vel, &hist};
  for (std::size_t k = 0; k < tables.size(); ++k) core::write_csv(out.csvs.at(k), *tables[k]);

  if (o.png) {
    FigureInputs fi;
    fi.bead_d_m = bead_d;
    fi.box_length_m = box.L;
    fi.box_depth_m = box.H;
    fi.network_radius_m_per_N = o.network_radius_m_per_N;
    fi.network_slab_m = o.network_slab_diameters * bead_d;
    for (const auto& r : results) {
      fi.strain.push_back(r.strain);
      fi.profiles.push_back(r.profile);
      fi.revs.push_back(r.revs);
      fi.znc.push_back(r.znc);
      fi.platen_stress_Pa.push_back(r.platen_stress_Pa);
      fi.velocity.push_back(r.velocity);
      fi.hist.push_back(r.hist);
    }
    fi.conv = &conv;
    fi.initial_network = network_of(*ref);
    fi.initial_region = results.front().region;
    fi.terminal_network = network_of(term);
    fi.terminal_region = rterm.region;
    out.pngs = draw_figures(fi, dir, o.force);
  }
  return out;
}

}  // namespace shearlab::dem
