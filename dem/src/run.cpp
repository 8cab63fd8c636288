// Observers, HDF5 output, checkpoints and the XDMF sidecar.
#include "shearlab/dem/run.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "run_file.hpp"
#include "run_io.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/core/progress.hpp"
#include "shearlab/core/xdmf.hpp"

namespace shearlab::dem {

namespace fs = std::filesystem;

std::string describe(const EngineInfo& i) {
  std::ostringstream os;
  os << i.beads << " beads, " << i.chains << " chains (" << i.links << " links, " << i.bends << " bends), "
     << i.walls << " walls in " << i.groups << " groups; dt = " << i.dt_s << " s (stability limit "
     << i.dt_limit_s << " s from " << i.dt_limit_reason << "); lightest bead " << i.min_mass_kg
     << " kg; density scale " << i.density_scale << "; " << i.threads << " threads";
  return os.str();
}

std::string describe(const StageTimes& t) {
  char buf[256];
  std::snprintf(
      buf, sizeof buf,
      "pair %.2f s, walls %.2f s, links %.2f s, gather+kick %.2f s, integrate %.2f s, neighbour %.2f s",
      t.pair, t.wall, t.link, t.gather, t.integrate, t.neighbor);
  return buf;
}

namespace {

std::vector<std::string> series_columns(const Engine& e) {
  std::vector<std::string> c{
      "step",      "time_s",         "kinetic_translational_J", "kinetic_rotational_J", "potential_gravity_J",
      "elastic_J", "total_energy_J", "frictional_contacts",     "coordination"};
  for (std::size_t g = 0; g < e.group_count(); ++g) {
    const auto n = e.group_state(static_cast<int>(g)).name;
    for (const char* s : {"_fx_N", "_fy_N", "_fz_N", "_dx_m", "_dy_m", "_dz_m"}) c.push_back(n + s);
  }
  return c;
}

void write_series_row(core::H5File& f, const Engine& e) {
  const auto en = e.energies();
  const double nc = static_cast<double>(e.frictional_contact_count());
  std::vector<double> row{static_cast<double>(e.step_count()),
                          e.time_s(),
                          en.kinetic_translational_J,
                          en.kinetic_rotational_J,
                          en.potential_gravity_J,
                          en.elastic_J,
                          en.total(),
                          nc,
                          2.0 * nc / static_cast<double>(e.size())};
  for (std::size_t g = 0; g < e.group_count(); ++g) {
    const auto s = e.group_state(static_cast<int>(g));
    for (int a = 0; a < 3; ++a) row.push_back(s.force_N[a]);
    for (int a = 0; a < 3; ++a) row.push_back(s.displacement_m[a]);
  }
  f.append_rows("/series/table", row, row.size());
}

class ProgressLine {
 public:
  ProgressLine(bool on, std::int64_t total, double dt) : on_(on), total_(total), dt_(dt) {
    tty_ = isatty(STDERR_FILENO) != 0;
    start_ = last_ = std::chrono::steady_clock::now();
  }
  void update(std::int64_t step, std::int64_t done_here, bool force = false) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!force && since < (tty_ ? 0.5 : 5.0)) return;
    last_ = now;
    const double el = std::chrono::duration<double>(now - start_).count();
    const double rate = el > 0 ? done_here / el : 0;
    const double eta = rate > 0 ? (total_ - step) / rate : -1;
    char buf[256];
    std::snprintf(buf, sizeof buf, "[dem] step %lld/%lld  t = %.6g/%.6g s  %.4g steps/s  elapsed %s  ETA %s",
                  static_cast<long long>(step), static_cast<long long>(total_), step * dt_, total_ * dt_,
                  rate, core::format_duration(el).c_str(), core::format_duration(eta).c_str());
    if (tty_)
      std::fprintf(stderr, "\r%s\033[K", buf);
    else
      std::fprintf(stderr, "%s\n", buf);
    std::fflush(stderr);
  }
  void done() {
    if (on_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool on_, tty_ = false;
  std::int64_t total_;
  double dt_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace

namespace detail {

std::string snap_name(std::int64_t step) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "s%012lld", static_cast<long long>(step));
  return buf;
}

namespace {

Vec3 add(const Vec3& a, const Vec3& b, double sb = 1.0) {
  return {a[0] + sb * b[0], a[1] + sb * b[1], a[2] + sb * b[2]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 unit(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  return {a[0] / n, a[1] / n, a[2] / n};
}

/// The walls at the snapshot's time as quadrilaterals for ParaView: a
/// rectangle as it is, translated by its group's displacement; an (infinite)
/// plane as a square through the projection of the beads' centroid, as wide
/// as the bounding box of the beads and rectangles (+10 %).
void write_walls(core::H5File& f, const std::string& g, const Engine& e, const Snapshot& s) {
  const auto& walls = e.scene().walls;
  if (walls.empty()) return;
  std::vector<Vec3> centre(walls.size());
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300}, centroid{0, 0, 0};
  auto extend = [&](const Vec3& p) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  };
  const std::size_t n = s.radius_m.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p{s.position_m[3 * i], s.position_m[3 * i + 1], s.position_m[3 * i + 2]};
    extend(p);
    centroid = add(centroid, p, 1.0 / static_cast<double>(n));
  }
  std::vector<std::int32_t> group(walls.size()), index(walls.size());
  std::vector<std::uint8_t> kind(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const int gi = e.group_index(walls[w].group.empty() ? "fixed" : walls[w].group);
    group[w] = gi;
    index[w] = static_cast<std::int32_t>(w);
    kind[w] = walls[w].type == WallType::Plane ? 0 : 1;
    centre[w] = add(walls[w].point_m, e.group_state(gi).displacement_m);
    if (kind[w] == 1)
      for (double su : {-1.0, 1.0})
        for (double sv : {-1.0, 1.0})
          extend(add(add(centre[w], walls[w].half_u_m, su), walls[w].half_v_m, sv));
  }
  const Vec3 diag = add(hi, lo, -1.0);
  const double half = std::max(1e-3, 0.55 * std::sqrt(std::max(0.0, dot(diag, diag))));
  std::vector<double> points;
  std::vector<std::int64_t> quads;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    Vec3 c = centre[w], u = walls[w].half_u_m, v = walls[w].half_v_m;
    if (kind[w] == 0) {
      const Vec3 nrm = unit(walls[w].normal);
      c = add(centroid, nrm, dot(add(c, centroid, -1.0), nrm));  // centroid projected onto the plane
      const Vec3 a = std::abs(nrm[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
      u = unit(cross(nrm, a));
      v = cross(nrm, u);
      for (int k = 0; k < 3; ++k) {
        u[k] *= half;
        v[k] *= half;
      }
    }
    // Corners in order around the quadrilateral.
    const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
    for (int k = 0; k < 4; ++k) {
      const Vec3 p = add(add(c, u, su[k]), v, sv[k]);
      points.insert(points.end(), p.begin(), p.end());
      quads.push_back(static_cast<std::int64_t>(4 * w + static_cast<std::size_t>(k)));
    }
  }
  const std::string wg = g + "/walls";
  f.create_group(wg);
  f.write(wg + "/points", points, {4 * walls.size(), 3});
  f.set_attr(wg + "/points", "units", "m");
  f.write(wg + "/quads", quads, {walls.size(), 4});
  f.write(wg + "/group", group);
  f.write(wg + "/index", index);
  f.write(wg + "/kind", kind);
  f.set_attr(wg + "/kind", "kind_names", "0 plane (drawn as a square), 1 rectangle");
}

}  // namespace

std::string write_snapshot(core::H5File& f, const Engine& e, bool contacts) {
  const auto s = e.snapshot();
  const std::string g = "/snapshots/" + snap_name(s.step);
  if (f.exists(g)) return g;
  f.create_group(g);
  f.set_attr(g, "step", static_cast<std::int64_t>(s.step));
  f.set_attr(g, "time_s", s.time_s);
  const std::size_t n = e.size();
  auto w3 = [&](const std::string& name, const std::vector<double>& v, const char* unit) {
    f.write(g + "/" + name, v, {n, 3});
    f.set_attr(g + "/" + name, "units", unit);
  };
  w3("position", s.position_m, "m");
  w3("velocity", s.velocity_m_s, "m/s");
  w3("angular_velocity", s.angular_velocity_rad_s, "rad/s");
  w3("rotation", s.rotation_rad, "rad");
  f.write(g + "/radius", s.radius_m);
  f.set_attr(g + "/radius", "units", "m");
  f.write(g + "/chain_id", s.chain_id);
  f.write(g + "/chain_index", s.chain_index);
  f.write(g + "/bend_angle", s.bend_angle_deg);
  f.set_attr(g + "/bend_angle", "units", "deg");
  write_walls(f, g, e, s);
  if (!contacts) return g;
  const auto c = e.contacts();
  const std::size_t m = c.size();
  std::vector<std::int64_t> pair(2 * m);
  std::vector<std::uint8_t> kind(m);
  std::vector<double> fn(3 * m), ft(3 * m), br(3 * m), ov(m);
  for (std::size_t k = 0; k < m; ++k) {
    pair[2 * k] = c[k].a;
    pair[2 * k + 1] = c[k].b;
    kind[k] = static_cast<std::uint8_t>(c[k].kind);
    for (int a = 0; a < 3; ++a) {
      fn[3 * k + a] = c[k].normal_force_N[a];
      ft[3 * k + a] = c[k].tangential_force_N[a];
      br[3 * k + a] = c[k].branch_m[a];
    }
    ov[k] = c[k].overlap_m;
  }
  const std::string cg = g + "/contacts";
  f.create_group(cg);
  f.set_attr(cg, "kind_names", "0 frictional, 1 link, 2 wall (b is then the wall index)");
  f.write(cg + "/pair", pair, {m, 2});
  f.write(cg + "/kind", kind);
  f.write(cg + "/normal_force", fn, {m, 3});
  f.set_attr(cg + "/normal_force", "units", "N");
  f.write(cg + "/tangential_force", ft, {m, 3});
  f.set_attr(cg + "/tangential_force", "units", "N");
  f.write(cg + "/branch", br, {m, 3});
  f.set_attr(cg + "/branch", "units", "m");
  f.write(cg + "/overlap", ov);
  f.set_attr(cg + "/overlap", "units", "m");
  const auto links = e.links();
  if (!links.empty()) {
    const std::string lg = g + "/links";
    f.create_group(lg);
    std::vector<std::int64_t> lp;
    std::vector<double> lf, ld;
    for (const auto& l : links) {
      lp.push_back(l.a);
      lp.push_back(l.b);
      lf.push_back(l.force_N);
      ld.push_back(l.distance_m);
    }
    f.write(lg + "/pair", lp, {links.size(), 2});
    f.write(lg + "/force", lf);
    f.set_attr(lg + "/force", "units", "N");
    f.set_attr(lg + "/force", "sign", "> 0 compressive, < 0 tensile");
    f.write(lg + "/distance", ld);
    f.set_attr(lg + "/distance", "units", "m");
  }
  const auto bends = e.bends();
  if (!bends.empty()) {
    // Every internal force on file: the stop's three-body forces close the
    // stress split (dem analyze).
    const std::string bg = g + "/bends";
    f.create_group(bg);
    f.set_attr(bg, "meaning", "bends beyond links.theta_max_deg, where the bending stop acts");
    const std::size_t nb = bends.size();
    std::vector<std::int64_t> tri;
    std::vector<double> ang, mom, force;
    tri.reserve(3 * nb);
    force.reserve(9 * nb);
    for (const auto& b : bends) {
      tri.insert(tri.end(), {b.a, b.b, b.c});
      ang.push_back(b.angle_deg);
      mom.push_back(b.moment_Nm);
      for (const Vec3* v : {&b.force_a_N, &b.force_b_N, &b.force_c_N})
        force.insert(force.end(), v->begin(), v->end());
    }
    f.write(bg + "/triple", tri, {nb, 3});
    f.set_attr(bg + "/triple", "meaning", "bead ids a, b, c in chain order, b the middle bead");
    f.write(bg + "/angle", ang);
    f.set_attr(bg + "/angle", "units", "deg");
    f.write(bg + "/moment", mom);
    f.set_attr(bg + "/moment", "units", "N m");
    f.write(bg + "/force", force, {nb, 3, 3});
    f.set_attr(bg + "/force", "units", "N");
    f.set_attr(bg + "/force", "meaning", "[bend, bead a/b/c, xyz]: force on each bead (they sum to zero)");
  }
  return g;
}

void write_xdmf(const std::string& h5_path, const std::string& xmf_path) {
  auto f = core::H5File::open(h5_path);
  const std::string h5 = fs::path(h5_path).filename().string();
  const std::vector<std::string> snaps =
      f.exists("/snapshots") ? f.list("/snapshots") : std::vector<std::string>{};
  auto item = [&](const std::string& dataset) { return core::xdmf_data_item(f, h5, dataset) + "\n"; };
  auto attribute = [&](const std::string& g, const char* name, const char* type, const char* centre) {
    return std::string("<Attribute Name=\"") + name + "\" AttributeType=\"" + type + "\" Center=\"" + centre +
           "\">\n" + item(g + "/" + name) + "</Attribute>\n";
  };
  std::ostringstream x;
  x << core::xdmf_open() << "<Grid Name=\"beads\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : snaps) {
    const std::string g = "/snapshots/" + s;
    x << "<Grid Name=\"" << s << "\" GridType=\"Uniform\">\n<Time Value=\"" << f.attr_double(g, "time_s")
      << "\"/>\n<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << f.dims(g + "/radius").at(0)
      << "\"/>\n<Geometry GeometryType=\"XYZ\">\n"
      << item(g + "/position") << "</Geometry>\n";
    for (const char* v : {"velocity", "angular_velocity", "rotation"}) x << attribute(g, v, "Vector", "Node");
    for (const char* v :
         {"radius", "bend_angle", "chain_id", "chain_index", "in_deformation_region", "region_along"})
      if (f.exists(g + "/" + v)) x << attribute(g, v, "Scalar", "Node");
    x << "</Grid>\n";
  }
  x << "</Grid>\n";
  // The walls at the same times: one quadrilateral per wall.
  std::ostringstream w;
  for (const auto& s : snaps) {
    const std::string g = "/snapshots/" + s, wg = g + "/walls";
    if (!f.exists(wg)) continue;
    w << "<Grid Name=\"walls_" << s << "\" GridType=\"Uniform\">\n<Time Value=\""
      << f.attr_double(g, "time_s") << "\"/>\n<Topology TopologyType=\"Quadrilateral\" NumberOfElements=\""
      << f.dims(wg + "/quads").at(0) << "\">\n"
      << item(wg + "/quads") << "</Topology>\n<Geometry GeometryType=\"XYZ\">\n"
      << item(wg + "/points") << "</Geometry>\n";
    for (const char* v : {"group", "index", "kind"}) w << attribute(wg, v, "Scalar", "Cell");
    w << "</Grid>\n";
  }
  if (!w.str().empty())
    x << "<Grid Name=\"walls\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
      << w.str() << "</Grid>\n";
  // The wall view (direct shear runs): each frame's rows of the /wall arrays
  // as a hyperslab, so the sidecar stays small at 200 frames.
  if (f.exists("/wall/frames")) {
    const auto t = f.read_table_column("/wall/frames", "time_s");
    const auto first = f.read_table_column("/wall/frames", "first_row");
    const auto count = f.read_table_column("/wall/frames", "bead_count");
    const std::size_t rows = f.dims("/wall/id").at(0);
    auto slab = [&](const std::string& dataset, std::size_t a, std::size_t n, int width) {
      std::ostringstream s;
      const std::string whole = core::xdmf_data_item(f, h5, dataset);
      s << "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" << n << (width > 1 ? " 3" : "") << "\">\n"
        << "<DataItem Dimensions=\"3 " << (width > 1 ? 2 : 1) << "\" Format=\"XML\">" << a
        << (width > 1 ? " 0 1 1 " : " 1 ") << n << (width > 1 ? " 3" : "") << "</DataItem>\n"
        << whole << "\n</DataItem>\n";
      return s.str();
    };
    x << "<Grid Name=\"wall_view\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < t.size(); ++k) {
      const auto a = static_cast<std::size_t>(first[k]), n = static_cast<std::size_t>(count[k]);
      if (n == 0 || a + n > rows) continue;
      x << "<Grid Name=\"wall_" << k << "\" GridType=\"Uniform\">\n<Time Value=\"" << t[k]
        << "\"/>\n<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
        << "\"/>\n<Geometry GeometryType=\"XYZ\">\n"
        << slab("/wall/position", a, n, 3) << "</Geometry>\n";
      for (const char* v : {"velocity", "angular_velocity"})
        x << "<Attribute Name=\"" << v << "\" AttributeType=\"Vector\" Center=\"Node\">\n"
          << slab(std::string("/wall/") + v, a, n, 3) << "</Attribute>\n";
      x << "<Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n"
        << slab("/wall/id", a, n, 1) << "</Attribute>\n</Grid>\n";
    }
    x << "</Grid>\n";
  }
  x << core::xdmf_close();
  core::write_text_atomic(xmf_path, x.str());
}

double unbalanced_force_ratio(const Engine& e, std::size_t moving) {
  double fsum = 0;
  for (std::size_t i = 0; i < moving; ++i) {
    const auto f = e.force(i);
    fsum += std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  }
  double csum = 0;
  std::size_t nc = 0;
  for (const auto& c : e.contacts()) {
    if (c.kind == ContactKind::Link) continue;
    const auto& f = c.normal_force_N;
    csum += std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    ++nc;
  }
  if (nc == 0 || csum <= 0 || moving == 0) return 1.0;
  return (fsum / static_cast<double>(moving)) / (csum / static_cast<double>(nc));
}

void write_row_major_table(core::H5File& f, const std::string& path, const std::vector<std::string>& columns,
                           const std::vector<std::string>& units, const std::vector<double>& row_major) {
  const std::size_t nc = columns.size(), rows = row_major.size() / nc;
  std::vector<std::vector<double>> cols(nc, std::vector<double>(rows));
  for (std::size_t c = 0; c < nc; ++c)
    for (std::size_t i = 0; i < rows; ++i) cols[c][i] = row_major[i * nc + c];
  f.write_table(path, columns, cols, units);
}

void fill_run_summary(RunSummary& s, const Engine& e, std::int64_t first_step,
                      std::chrono::steady_clock::time_point t0) {
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.steps = e.step_count() - first_step;
  s.final_step = e.step_count();
  s.simulated_s = e.time_s();
  s.particle_steps_per_s = s.wall_s > 0 ? s.steps * static_cast<double>(e.size()) / s.wall_s : 0;
  s.times = e.stage_times();
}

void write_info(core::H5File& h, const EngineInfo& i) {
  h.create_group("/info");
  h.set_attr("/info", "beads", static_cast<std::int64_t>(i.beads));
  h.set_attr("/info", "chains", static_cast<std::int64_t>(i.chains));
  h.set_attr("/info", "links", static_cast<std::int64_t>(i.links));
  h.set_attr("/info", "dt_s", i.dt_s);
  h.set_attr("/info", "dt_limit_s", i.dt_limit_s);
  h.set_attr("/info", "dt_limit_reason", i.dt_limit_reason);
  h.set_attr("/info", "density_scale", i.density_scale);
  h.set_attr("/info", "threads", i.threads);
  h.set_attr("/info", "pair_simd_lanes", i.pair_simd_lanes);
  h.set_attr("/info", "link_force_sign", "> 0 compressive, < 0 tensile");
}

}  // namespace detail

using detail::write_snapshot;
using detail::write_xdmf;

RunSummary run_scene(const Scene& scene, const core::Json& config, const RunOptions& opt) {
  detail::RunFile rf(opt, config);
  Engine e(scene);  // validates everything before any step or file
  RunSummary sum;
  sum.info = e.info();
  sum.resumed = rf.open(
      [&](core::H5File& h) {
        detail::write_info(h, e.info());
        h.create_group("/series");
        h.write("/series/columns", series_columns(e));
        if (scene.output.series_every > 0) write_series_row(h, e);
        if (scene.output.snapshot_every > 0) write_snapshot(h, e, scene.output.contacts);
      },
      [&](const core::H5File& h) { e.load_state(h, "/checkpoint"); });
  if (sum.resumed) sum.resumed_from_step = e.step_count();
  const std::int64_t total = scene.time.steps;
  const auto& out = scene.output;
  auto next_multiple = [](std::int64_t s, std::int64_t every) {
    return every > 0 ? (s / every + 1) * every : std::numeric_limits<std::int64_t>::max();
  };
  ProgressLine progress(opt.progress, total, e.info().dt_s);
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t first = e.step_count();
  while (e.step_count() < total) {
    const std::int64_t s = e.step_count();
    std::int64_t target =
        std::min({total, next_multiple(s, out.series_every), next_multiple(s, out.snapshot_every),
                  next_multiple(s, out.checkpoint_every), s + 200});
    if (opt.stop_after_step >= 0 && opt.stop_after_step > s) target = std::min(target, opt.stop_after_step);
    e.step(target - s);
    const std::int64_t now = e.step_count();
    if (out.series_every > 0 && now % out.series_every == 0) write_series_row(rf.file(), e);
    if (out.snapshot_every > 0 && now % out.snapshot_every == 0) write_snapshot(rf.file(), e, out.contacts);
    if (out.checkpoint_every > 0 && now % out.checkpoint_every == 0 && now < total)
      rf.checkpoint([&](core::H5File& h) { e.save_state(h, "/checkpoint"); });
    progress.update(now, now - first);
    if (opt.stop_after_step >= 0 && now >= opt.stop_after_step) {
      sum.stopped_early = true;
      break;
    }
  }
  progress.update(e.step_count(), e.step_count() - first, true);
  progress.done();
  detail::fill_run_summary(sum, e, first, t0);
  if (sum.stopped_early) {
    rf.close_unfinished();
    return sum;
  }
  write_snapshot(rf.file(), e, out.contacts);  // the final state, always
  rf.publish();
  return sum;
}

}  // namespace shearlab::dem
