// The wall view (issue 13, part 1): the camera's raster of the beads behind
// the transparent wall and the truth field, on hand-made views whose answer
// is known in closed form.
#include "shearlab/dem/wall_view.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../test_util.hpp"
#include "shearlab/core/error.hpp"
#include "shearlab/core/hdf5.hpp"

using namespace shearlab;

namespace {

constexpr double kR = 1e-3;  // bead radius, m

/// A view of a 20 x 20 mm wall: beads touching the y_min wall on a square
/// lattice of spacing 2r, rows up to z_top; frame 1 moves every bead by
/// (dx(z), dz).
dem::WallView lattice_view(double dz, double (*dx)(double z), double z_top = 0.014,
                           const std::string& wall = "y_min") {
  dem::WallView v;
  v.path = "lattice";
  v.wall = wall;
  v.wall_y_m = wall == "y_min" ? 0.0 : 0.02;
  v.depth_m = 3 * kR;
  v.frame_interval_s = 0.01;
  v.radius_m = kR;
  v.box_length_m = 0.02;
  v.box_width_m = 0.02;
  v.box_depth_m = 0.02;
  v.gap_m = 0;
  v.shear_plane_z_m = 0.01;
  v.shear_speed_m_s = 0.001;
  for (int k = 0; k < 2; ++k) {
    dem::WallFrame f;
    f.frame = k;
    f.time_s = 0.01 * k;
    f.shear_strain = 0.001 * k;
    f.platen_z_m = 0.02;  // the view reaches 20 mm up: the void above z_top is empty
    std::int64_t id = 0;
    for (double z = kR; z < z_top; z += 2 * kR)
      for (double x = kR; x < 0.02; x += 2 * kR) {
        f.id.push_back(id++);
        const double y = wall == "y_min" ? kR : 0.02 - kR;
        f.position_m.insert(f.position_m.end(), {x + k * dx(z), y, z + k * dz});
        f.velocity_m_s.insert(f.velocity_m_s.end(), {0, 0, 0});
        f.angular_velocity_rad_s.insert(f.angular_velocity_rad_s.end(), {0, 0, 0});
      }
    v.frames.push_back(f);
  }
  return v;
}

double uniform_dx(double) { return 4e-5; }  // 0.3 px at 7.5 px/mm
double linear_dx(double z) { return 4e-3 * (0.014 - z); }

dem::RenderOptions quiet_camera() {
  dem::RenderOptions o;
  o.camera.noise = 0;
  o.camera.blur_px = 0;
  return o;
}

}  // namespace

TEST(WallTruth, UniformMotionIsRecoveredExactlyAtEveryCoveredNode) {
  const auto view = lattice_view(-2e-5, uniform_dx);
  const auto t = dem::wall_truth(view, quiet_camera());
  ASSERT_EQ(t.pairs.size(), 1u);
  const auto& f = t.pairs[0].field;
  const double s = 7500.0;  // px per m
  std::size_t valid = 0, invalid_in_void = 0;
  for (std::size_t r = 0; r < f.ny(); ++r)
    for (std::size_t c = 0; c < f.nx(); ++c) {
      const std::size_t i = f.index(r, c);
      // Image y down: the sample (z < 14 mm) is the bottom 105 of 150 rows.
      const double z = 0.02 - (f.y[r] + 0.5) / s;
      if (f.valid[i]) {
        ++valid;
        EXPECT_NEAR(f.u[i], 4e-5 * s, 1e-9);
        EXPECT_NEAR(f.v[i], 2e-5 * s, 1e-9);  // down in the image
      } else if (z > 0.014 + 8 / s) {
        ++invalid_in_void;
        EXPECT_TRUE(std::isnan(f.u[i]));
      }
      if (z < 0.013 - 8 / s) {
        EXPECT_TRUE(f.valid[i]) << "row " << r << " col " << c;
      }
      if (z > 0.014 + 8 / s) {
        EXPECT_FALSE(f.valid[i]) << "void above the sample at row " << r;
      }
      // A square lattice of touching discs covers pi/4 of the wall.
      if (z < 0.013 - 8 / s && z > 8 / s) {
        EXPECT_NEAR(f.extra.at("coverage")[i], M_PI / 4, 0.06);
      }
    }
  EXPECT_GT(valid, 200u);
  EXPECT_GT(invalid_in_void, 20u);
  // Per bead: the centre displacement, in px, image axes.
  ASSERT_FALSE(t.beads.empty());
  for (const auto& b : t.beads) {
    EXPECT_NEAR(b.u_px, 0.3, 1e-9);
    EXPECT_NEAR(b.v_px, 0.15, 1e-9);
    EXPECT_GT(b.seen_px, 0.0);
  }
  EXPECT_DOUBLE_EQ(t.header.calibration.mm_per_px, 1 / 7.5);
  EXPECT_DOUBLE_EQ(t.header.calibration.frame_interval_s, 0.01);
  EXPECT_DOUBLE_EQ(t.header.calibration.shear_speed_mm_per_s, 1.0);
}

TEST(WallTruth, TheMirroredWallSeesTheShearDirectionReversed) {
  const auto a = dem::wall_truth(lattice_view(0, uniform_dx, 0.014, "y_min"), quiet_camera());
  const auto b = dem::wall_truth(lattice_view(0, uniform_dx, 0.014, "y_max"), quiet_camera());
  const auto &fa = a.pairs[0].field, &fb = b.pairs[0].field;
  std::size_t n = 0;
  for (std::size_t i = 0; i < fa.size(); ++i)
    if (fa.valid[i] && fb.valid[i]) {
      EXPECT_NEAR(fa.u[i], 0.3, 1e-9);
      EXPECT_NEAR(fb.u[i], -0.3, 1e-9);
      ++n;
    }
  EXPECT_GT(n, 200u);
}

TEST(WallTruth, ALinearShearIsTheKernelMeanOfTheBeadsSeen) {
  // dx = a (z_top - z): rows of beads move as steps; a node's value is the
  // area-weighted mean of the rows under its window, so it stays within
  // the steps' range over the window and follows the line on average.
  const auto t = dem::wall_truth(lattice_view(0, linear_dx), quiet_camera());
  const auto& f = t.pairs[0].field;
  const double s = 7500.0;
  double err2 = 0;
  std::size_t n = 0;
  for (std::size_t r = 0; r < f.ny(); ++r)
    for (std::size_t c = 0; c < f.nx(); ++c) {
      const std::size_t i = f.index(r, c);
      if (!f.valid[i]) continue;
      const double z = 0.02 - (f.y[r] + 0.5) / s;
      const double expect = linear_dx(z) * s;
      // Within one bead diameter of the line's value on either side.
      EXPECT_NEAR(f.u[i], expect, 4e-3 * 2 * kR * s + 1e-9) << "row " << r;
      err2 += (f.u[i] - expect) * (f.u[i] - expect);
      ++n;
    }
  ASSERT_GT(n, 100u);
  EXPECT_LT(std::sqrt(err2 / n), 0.35 * 4e-3 * 2 * kR * s);
}

TEST(WallTruth, AGaussianKernelAgreesWithTheBoxOnUniformMotion) {
  auto o = quiet_camera();
  o.truth.kernel = dem::TruthKernel::Gaussian;
  const auto t = dem::wall_truth(lattice_view(0, uniform_dx), o);
  std::size_t n = 0;
  for (std::size_t i = 0; i < t.pairs[0].field.size(); ++i)
    if (t.pairs[0].field.valid[i]) {
      EXPECT_NEAR(t.pairs[0].field.u[i], 0.3, 1e-9);
      ++n;
    }
  EXPECT_GT(n, 200u);
}

TEST(WallRender, ABeadShowsItsHighlightTowardsTheLightAndTheBackgroundElsewhere) {
  dem::WallView v = lattice_view(0, uniform_dx);
  for (auto& f : v.frames) {  // one bead in the middle of the view
    f.id = {7};
    f.position_m = {0.01, kR, 0.01};
    f.velocity_m_s = f.angular_velocity_rad_s = {0, 0, 0};
  }
  auto o = quiet_camera().camera;
  const auto cam = dem::camera_view(v, o);
  EXPECT_EQ(cam.width_px, 150);
  EXPECT_EQ(cam.height_px, 150);
  for (const bool mirrored : {false, true}) {  // x_of_column inverts column, on either wall
    dem::CameraView c = cam;
    c.mirrored = mirrored;
    for (double x : {0.0, 0.0031, 0.02}) EXPECT_NEAR(c.x_of_column(c.column(x)), x, 1e-15);
  }
  o.brightness_spread = 0;
  o.specular = 0.5;  // below full scale at the highlight (the default clips it, as a metal bead does)
  o.light_direction = {0, 0, 1};  // from the camera: the highlight at the bead's centre
  auto r = dem::render_wall_frame(v, 0, o);
  auto argmax = [](const core::ImageF& im) {
    int bi = 0, bj = 0;
    for (int i = 0; i < im.height; ++i)
      for (int j = 0; j < im.width; ++j)
        if (im.at(i, j) > im.at(bi, bj)) {
          bi = i;
          bj = j;
        }
    return std::pair<int, int>{bi, bj};
  };
  const double c = cam.column(0.01), row = cam.row(0.01);
  auto [i0, j0] = argmax(r.image);
  EXPECT_NEAR(j0, c, 1.0);
  EXPECT_NEAR(i0, row, 1.0);
  // The bead centre falls between pixels: the brightest pixel averages the
  // highlight over half a pixel off its apex.
  EXPECT_NEAR(r.image.at(i0, j0), 255 * (o.ambient + o.diffuse + o.specular), 255 * 0.12);
  EXPECT_NEAR(r.image.at(2, 2), 255 * o.background, 1e-3);  // nothing seen in the corner
  EXPECT_EQ(r.bead_at[0], -1);
  // Light from the upper left: the highlight moves up and left of the centre.
  o.light_direction = {-1, 1, 1};
  r = dem::render_wall_frame(v, 0, o);
  auto [i1, j1] = argmax(r.image);
  EXPECT_LT(j1, c - 2);
  EXPECT_LT(i1, row - 2);
  // A bead one diameter deeper is dimmer by exp(-depth_falloff).
  o.light_direction = {0, 0, 1};
  const auto front = dem::render_wall_frame(v, 0, o);
  for (auto& f : v.frames) f.position_m[1] = 3 * kR;
  const auto deep = dem::render_wall_frame(v, 0, o);
  EXPECT_NEAR(deep.image.at(i0, j0) / front.image.at(i0, j0), std::exp(-1.0), 1e-4);
}

TEST(WallRender, NoiseAndBitDepthFollowTheOptions) {
  const auto v = lattice_view(0, uniform_dx);
  dem::CameraOptions o;
  o.blur_px = 0;
  o.noise = 0.01;
  o.bit_depth = 16;
  const auto a = dem::render_wall_frame(v, 0, o);
  o.noise = 0;
  const auto b = dem::render_wall_frame(v, 0, o);
  double d2 = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.image.data.size(); ++i) {
    EXPECT_GE(a.image.data[i], 0.0f);
    EXPECT_LE(a.image.data[i], 65535.0f);
    if (b.image.data[i] > 0.05 * 65535 && b.image.data[i] < 0.9 * 65535) {  // not clipped
      d2 += std::pow(a.image.data[i] - b.image.data[i], 2);
      ++n;
    }
  }
  ASSERT_GT(n, 1000u);
  EXPECT_NEAR(std::sqrt(d2 / n), 0.01 * 65535, 0.001 * 65535);
}

TEST(WallView, ARunWithoutAWallViewIsAOneLineErrorThatSaysHowToRecordIt) {
  test::TempDir d;
  {
    auto f = core::H5File::create(d / "run.h5");
    f.create_group("/direct_shear");
  }
  try {
    dem::read_wall_view(d / "run.h5");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("output.wall_every_strain"), std::string::npos) << e.what();
  }
  EXPECT_THROW(dem::read_wall_view(d / "missing.h5"), InputError);
  {
    auto f = core::H5File::create(d / "plain.h5");
    f.create_group("/series");
  }
  EXPECT_THROW(dem::read_wall_view(d / "plain.h5"), InputError);
}

TEST(WallView, RenderOptionsOutsideTheirRangesAreConfigErrors) {
  const auto v = lattice_view(0, uniform_dx);
  auto o = quiet_camera();
  o.camera.px_per_mm = -1;
  EXPECT_THROW(dem::wall_truth(v, o), ConfigError);
  o = quiet_camera();
  o.camera.light_direction = {0, 0, 0};
  EXPECT_THROW(dem::wall_truth(v, o), ConfigError);
  o = quiet_camera();
  o.strain_min = 0.5;  // no frame left
  EXPECT_THROW(dem::wall_truth(v, o), ConfigError);
  EXPECT_THROW(dem::render_options_from_json(core::Json::parse(R"({"camera": {"zoom": 2}})")), ConfigError);
}
