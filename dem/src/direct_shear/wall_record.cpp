// The wall view's recording (wall_record.hpp).
#include "wall_record.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "shearlab/dem/wall_view.hpp"

namespace shearlab::dem::ds {

namespace {
constexpr const char* kFramesRaw = "/direct_shear/wall_frames_raw";
constexpr const char* kBeadsRaw = "/direct_shear/wall_beads_raw";
constexpr std::size_t kFrameCols = 8, kBeadCols = 10;

double wall_y(const DirectShearOptions& o) { return o.box.transparent_wall == "y_min" ? 0.0 : o.box.width_m; }
}  // namespace

void record_wall_frame(core::H5File& f, const DirectShearOptions& o, const ShearRig& P, const Engine& e,
                       const Protocol& p, std::int64_t k) {
  const double yw = wall_y(o), depth = o.output.wall_depth_diameters * 2 * P.geo().r;
  std::vector<double> beads;
  std::int64_t count = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    const Vec3 x = e.position(i);
    if (!(std::abs(x[1] - yw) <= depth)) continue;
    const Vec3 v = e.velocity(i), w = e.angular_velocity(i);
    beads.insert(beads.end(), {static_cast<double>(i), x[0], x[1], x[2], v[0], v[1], v[2], w[0], w[1], w[2]});
    ++count;
  }
  const double delta = P.shear_disp(p);
  f.append_rows(kFramesRaw,
                {static_cast<double>(k), static_cast<double>(e.step_count()), e.time_s(), delta / P.geo().L,
                 delta, delta + p.x0, P.platen_z(), static_cast<double>(count)},
                kFrameCols);
  if (count > 0) f.append_rows(kBeadsRaw, beads, kBeadCols);
}

void finish_wall_view(core::H5File& f, const DirectShearOptions& o, const ShearRig& P) {
  if (!f.exists(kFramesRaw)) return;
  std::vector<std::size_t> dims;
  const auto fr = f.read_double(kFramesRaw, &dims);
  const std::size_t n = dims.at(0);
  std::vector<double> beads;
  std::size_t m = 0;
  if (f.exists(kBeadsRaw)) {
    beads = f.read_double(kBeadsRaw, &dims);
    m = dims.at(0);
  }
  const std::vector<std::string>& names = wall_frame_columns();
  std::vector<std::vector<double>> cols(names.size(), std::vector<double>(n));
  double first = 0;
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < 7; ++c) cols[c][r] = fr[r * kFrameCols + c];
    cols[7][r] = first;
    cols[8][r] = fr[r * kFrameCols + 7];
    first += fr[r * kFrameCols + 7];
  }
  const std::string g = "/wall";
  f.create_group(g);
  f.write_table(g + "/frames", names, cols, {"1", "1", "s", "1", "m", "m", "m", "1", "1"});
  std::vector<std::int64_t> id(m);
  std::vector<double> pos(3 * m), vel(3 * m), spin(3 * m);
  for (std::size_t b = 0; b < m; ++b) {
    const double* row = &beads[b * kBeadCols];
    id[b] = static_cast<std::int64_t>(row[0]);
    for (int a = 0; a < 3; ++a) {
      pos[3 * b + a] = row[1 + a];
      vel[3 * b + a] = row[4 + a];
      spin[3 * b + a] = row[7 + a];
    }
  }
  f.write(g + "/id", id);
  f.set_attr(g + "/id", "meaning", "bead index, the same as in /snapshots and /checkpoint");
  f.write(g + "/position", pos, {m, 3});
  f.set_attr(g + "/position", "units", "m");
  f.write(g + "/velocity", vel, {m, 3});
  f.set_attr(g + "/velocity", "units", "m/s");
  f.write(g + "/angular_velocity", spin, {m, 3});
  f.set_attr(g + "/angular_velocity", "units", "rad/s");
  f.set_attr(
      g, "meaning",
      "the beads within depth_m of the transparent wall, one frame every frame_interval_s of shearing; "
      "frame k's beads are rows first_row .. first_row + bead_count - 1 of id, position, velocity, "
      "angular_velocity (engine frame, m)");
  f.set_attr(g, "transparent_wall", o.box.transparent_wall);
  f.set_attr(g, "wall_y_m", wall_y(o));
  f.set_attr(g, "depth_m", o.output.wall_depth_diameters * 2 * P.geo().r);
  f.set_attr(g, "every_strain", o.output.wall_every_strain);
  f.set_attr(g, "frame_interval_s", static_cast<double>(P.wall_frame_steps()) * P.dt());
  f.set_attr(g, "radius_m", P.geo().r);
  f.set_attr(g, "box_length_m", P.geo().L);
  f.set_attr(g, "box_width_m", P.geo().W);
  f.set_attr(g, "box_depth_m", P.geo().H);
  f.set_attr(g, "gap_m", P.geo().g);
  f.set_attr(g, "shear_plane_z_m", 0.5 * (P.geo().z_gap_lo + P.geo().z_gap_hi));
  f.set_attr(g, "shear_speed_m_s", o.shear.speed_m_s);
  f.remove(kFramesRaw);
  if (f.exists(kBeadsRaw)) f.remove(kBeadsRaw);
}

}  // namespace shearlab::dem::ds
