// The wall view's file form and the render options' keys (wall_view.hpp).
#include <cmath>

#include "shearlab/core/error.hpp"
#include "shearlab/core/fs.hpp"
#include "shearlab/core/hdf5.hpp"
#include "shearlab/dem/wall_view.hpp"

namespace shearlab::dem {

using core::closed;
using core::open_closed;

const std::vector<std::string>& wall_frame_columns() {
  static const std::vector<std::string> c{
      "frame",          "step",       "time_s",    "shear_strain", "shear_displacement_m",
      "lower_half_x_m", "platen_z_m", "first_row", "bead_count"};
  return c;
}

WallView read_wall_view(const std::string& run_h5) {
  if (!core::file_exists(run_h5)) throw InputError("'" + run_h5 + "' does not exist: check the path");
  const core::H5File f = core::H5File::open(run_h5);
  if (!f.exists("/direct_shear"))
    throw InputError("'" + run_h5 +
                     "' is not a finished direct shear run (no /direct_shear): the wall view "
                     "comes from 'shearlab dem run' of a direct_shear scene");
  if (!f.exists("/wall"))
    throw InputError("'" + run_h5 +
                     "' has no wall view (/wall): run it again with output.wall_every_strain > 0 "
                     "(e.g. --set output.wall_every_strain=0.001)");
  WallView w;
  w.path = run_h5;
  const std::string g = "/wall";
  w.wall = f.attr_string(g, "transparent_wall");
  w.wall_y_m = f.attr_double(g, "wall_y_m");
  w.depth_m = f.attr_double(g, "depth_m");
  w.frame_interval_s = f.attr_double(g, "frame_interval_s");
  w.radius_m = f.attr_double(g, "radius_m");
  w.box_length_m = f.attr_double(g, "box_length_m");
  w.box_width_m = f.attr_double(g, "box_width_m");
  w.box_depth_m = f.attr_double(g, "box_depth_m");
  w.gap_m = f.attr_double(g, "gap_m");
  w.shear_plane_z_m = f.attr_double(g, "shear_plane_z_m");
  w.shear_speed_m_s = f.attr_double(g, "shear_speed_m_s");
  const auto col = [&](const char* name) { return f.read_table_column(g + "/frames", name); };
  const auto frame = col("frame"), step = col("step"), t = col("time_s"), gam = col("shear_strain"),
             del = col("shear_displacement_m"), lx = col("lower_half_x_m"), pz = col("platen_z_m"),
             first = col("first_row"), count = col("bead_count");
  const auto id = f.read_int64(g + "/id");
  const auto pos = f.read_double(g + "/position"), vel = f.read_double(g + "/velocity"),
             spin = f.read_double(g + "/angular_velocity");
  if (pos.size() != 3 * id.size() || vel.size() != pos.size() || spin.size() != pos.size())
    throw InputError("'" + run_h5 + "': /wall/id, position, velocity and angular_velocity disagree in size");
  w.frames.resize(frame.size());
  for (std::size_t k = 0; k < frame.size(); ++k) {
    WallFrame& fr = w.frames[k];
    fr.frame = static_cast<std::int64_t>(frame[k]);
    fr.step = static_cast<std::int64_t>(step[k]);
    fr.time_s = t[k];
    fr.shear_strain = gam[k];
    fr.shear_displacement_m = del[k];
    fr.lower_half_x_m = lx[k];
    fr.platen_z_m = pz[k];
    const auto a = static_cast<std::size_t>(first[k]), n = static_cast<std::size_t>(count[k]);
    if (a + n > id.size())
      throw InputError("'" + run_h5 + "': /wall/frames row " + std::to_string(k) +
                       " points past the bead arrays");
    fr.id.assign(id.begin() + a, id.begin() + a + n);
    fr.position_m.assign(pos.begin() + 3 * a, pos.begin() + 3 * (a + n));
    fr.velocity_m_s.assign(vel.begin() + 3 * a, vel.begin() + 3 * (a + n));
    fr.angular_velocity_rad_s.assign(spin.begin() + 3 * a, spin.begin() + 3 * (a + n));
  }
  if (w.frames.empty()) throw InputError("'" + run_h5 + "': the wall view holds no frame");
  return w;
}

namespace {

const std::vector<std::pair<TruthKernel, const char*>> kKernel = {{TruthKernel::Box, "box"},
                                                                  {TruthKernel::Gaussian, "gaussian"}};

const core::Fields<CameraOptions>& camera_fields() {
  static const core::Fields<CameraOptions> table = [] {
    using C = CameraOptions;
    core::Fields<C> f;
    f.add("px_per_mm", &C::px_per_mm, "px/mm", "Image scale (7.5: 15 px per 2 mm bead, the lab's)")
        .range(open_closed(0, 1000));
    f.add("x_min_m", &C::x_min_m, "m", "Field of view: left edge along the shear direction (engine frame)")
        .range(core::any_finite());
    f.add("width_m", &C::width_m, "m", "Field of view width; 0 = the box length").range(closed(0, 100));
    f.add("z_min_m", &C::z_min_m, "m", "Field of view: bottom edge (engine frame, 0 = the box floor)")
        .range(core::any_finite());
    f.add("height_m", &C::height_m, "m", "Field of view height; 0 = both halves and the gap")
        .range(closed(0, 100));
    f.add("ambient", &C::ambient, "fraction of full scale", "Ambient light on the beads")
        .range(closed(0, 10));
    f.add("diffuse", &C::diffuse, "fraction of full scale", "Diffuse (Lambert) reflection of the beads")
        .range(closed(0, 10));
    f.add("specular", &C::specular, "fraction of full scale", "Specular highlight (Blinn-Phong) of the beads")
        .range(closed(0, 10));
    f.add("shininess", &C::shininess, "", "Blinn-Phong exponent: larger = smaller highlight")
        .range(closed(1, 10000));
    f.add("light_direction", &C::light_direction, "",
          "Towards the light in camera axes (right, up, towards the camera); normalised")
        .range(closed(-1e3, 1e3));
    f.add("brightness_spread", &C::brightness_spread, "", "Per-bead brightness spread, +- this fraction")
        .range(closed(0, 0.5));
    f.add("depth_falloff", &C::depth_falloff, "per bead diameter",
          "Light lost with depth behind the wall: factor exp(-depth_falloff depth / d)")
        .range(closed(0, 100));
    f.add("background", &C::background, "fraction of full scale", "Grey level where no bead is seen")
        .range(closed(0, 1));
    f.add("reflection", &C::reflection, "fraction of full scale",
          "Reflections off the acrylic: uniform veiling glare; 0 = none")
        .range(closed(0, 1));
    f.add("exposure", &C::exposure, "", "Multiplies the light before clipping").range(open_closed(0, 1000));
    f.add("noise", &C::noise, "fraction of full scale", "Sensor read noise (Gaussian standard deviation)")
        .range(closed(0, 1));
    f.add("blur_px", &C::blur_px, "px", "Optics blur, Gaussian standard deviation; 0 = none")
        .range(closed(0, 50));
    f.add("supersample", &C::supersample, "", "Sub-samples per pixel along each axis (antialiasing)")
        .range(closed(1, 8));
    f.add("bit_depth", &C::bit_depth, "bits", "Bits per pixel of the images").one_of({8, 16});
    f.add("seed", &C::seed, "", "Seed of the noise (frame k: seed + k)");
    f.cross_check([](const C& o, const std::string& path, core::Violations& v) {
      const auto& l = o.light_direction;
      v.check(l[0] * l[0] + l[1] * l[1] + l[2] * l[2] > 1e-12, path + ".light_direction",
              std::string("[0, 0, 0]"), "a non-zero direction");
    });
    return f;
  }();
  return table;
}

const core::Fields<TruthOptions>& truth_fields() {
  static const core::Fields<TruthOptions> table = [] {
    using T = TruthOptions;
    core::Fields<T> f;
    f.add("window_px", &T::window_px, "px",
          "Grid nodes at the centres of windows this size (as the PIV's final pass places them)")
        .range(closed(2, 4096));
    f.add("step_px", &T::step_px, "px", "Grid node spacing").range(closed(1, 4096));
    f.add_enum("kernel", &T::kernel, kKernel,
               "Averaging kernel: box = the window's mean; gaussian = sigma window/4 out to 3 sigma");
    f.add("min_coverage", &T::min_coverage, "",
          "A node is valid when beads cover at least this fraction of its kernel")
        .range(open_closed(0, 1));
    return f;
  }();
  return table;
}

}  // namespace

const core::Fields<RenderOptions>& render_fields() {
  static const core::Fields<RenderOptions> table = [] {
    using R = RenderOptions;
    core::Fields<R> f;
    f.group("camera", &R::camera, camera_fields());
    f.group("truth", &R::truth, truth_fields());
    f.add("every_frames", &R::every_frames, "frames",
          "Render every this many recorded frames (the frame interval grows with it)")
        .range(closed(1, 1000000));
    f.add("strain_min", &R::strain_min, "", "Render frames from this shear strain on").range(closed(0, 10));
    f.add("strain_max", &R::strain_max, "", "... up to this shear strain; 0 = to the end")
        .range(closed(0, 10));
    f.cross_check([](const R& o, const std::string& path, core::Violations& v) {
      if (o.strain_max > 0)
        v.check(o.strain_max > o.strain_min, path + ".strain_max", o.strain_max, "> strain_min (or 0)");
    });
    return f;
  }();
  return table;
}

core::Json to_json(const RenderOptions& o) { return render_fields().to_json(o); }

RenderOptions render_options_from_json(const core::Json& j) { return render_fields().load(j, "render"); }

}  // namespace shearlab::dem
