#include "synthetic_set.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <vector>

#include "shearlab/core/fs.hpp"
#include "shearlab/core/image_io.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::piv::testing {
namespace {

struct Case {
  std::string name;
  std::uint64_t seed;
  double noise_sigma;
  double max_shift_px;  ///< bounds the displacement: sets the margin of particles
  std::function<void(double x, double y, double& u, double& v)> field;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  auto uniform = [](double s) {
    return [s](double, double, double& u, double& v) {
      u = s;
      v = -s / 2;
    };
  };
  for (int t = 0; t <= 10; ++t) {
    char name[32];
    std::snprintf(name, sizeof name, "uniform_s%d.%d", t / 10, t % 10);
    out.push_back({name, 1000u + t, 0.0, t / 10.0, uniform(t / 10.0)});
  }
  out.push_back({"uniform_s2.5", 1011, 0.0, 2.5, uniform(2.5)});
  out.push_back({"uniform_s5.3", 1012, 0.0, 5.3, uniform(5.3)});
  out.push_back({"uniform_s2.5_n5", 1013, 5.0, 2.5, uniform(2.5)});
  out.push_back({"shearband", 1014, 0.0, 4.0, [](double, double y, double& u, double& v) {
                   u = 2.0 * (1.0 + std::erf((y - 256.0) / 12.0));
                   v = 0.0;
                 }});
  out.push_back({"linshear", 1015, 0.0, 0.02 * 300, [](double, double y, double& u, double& v) {
                   u = 0.02 * (y - 256.0);
                   v = 0.0;
                 }});
  return out;
}

void render(const Case& c, const std::string& dir) {
  synth::SynthOptions o;  // the anchor model: 512x512, d_p 3 px, 0.02 ppp, U[180, 255]
  o.seed = c.seed;
  o.noise_sigma = c.noise_sigma;
  // The generator's margin comes from a field; a uniform one of the largest
  // shift keeps the image covered whatever the case's own field does.
  synth::FieldSpec margin;
  margin.u0_px = c.max_shift_px;
  margin.v0_px = c.max_shift_px;
  synth::Scene scene = synth::make_initial_scene(o, margin, 2);
  const core::ImageF a = synth::render_frame(o, scene, 0);
  for (std::size_t k = 0; k < scene.size(); ++k) {
    double u = 0, v = 0;
    c.field(scene.x[k], scene.y[k], u, v);
    scene.x[k] += u;
    scene.y[k] += v;
  }
  const core::ImageF b = synth::render_frame(o, scene, 1);
  core::write_image(dir + c.name + "_A.png", a, o.bit_depth);
  core::write_image(dir + c.name + "_B.png", b, o.bit_depth);
}

/// True when the file is missing or older than this test binary: a rebuilt
/// binary may hold a changed generator (synth is linked in statically).
bool stale(const std::string& path) {
  std::error_code ec;
  const auto t = std::filesystem::last_write_time(path, ec);
  if (ec) return true;
  const auto exe = std::filesystem::last_write_time("/proc/self/exe", ec);
  return !ec && t < exe;
}

}  // namespace

std::string synthetic_dir() {
  static const std::string dir = [] {
    const std::string d = std::string(SHEARLAB_TEST_GENERATED_DIR) + "/piv_synthetic/";
    core::ensure_dir(d);
    for (const auto& c : cases())
      if (stale(d + c.name + "_A.png") || stale(d + c.name + "_B.png")) render(c, d);
    return d;
  }();
  return dir;
}

}  // namespace shearlab::piv::testing
