// The exact displacement fields and their JSON form.
#include <cmath>
#include <sstream>

#include "shearlab/core/error.hpp"
#include "shearlab/synth/synth.hpp"

namespace shearlab::synth {

namespace {

constexpr double kPi = 3.141592653589793238462643;

const std::vector<std::pair<FieldKind, const char*>>& field_names() {
  static const std::vector<std::pair<FieldKind, const char*>> names = {
      {FieldKind::Uniform, "uniform"},
      {FieldKind::LinearShear, "linear_shear"},
      {FieldKind::TanhBand, "tanh_band"},
      {FieldKind::Rotation, "rotation"},
      {FieldKind::Sinusoid, "sinusoid"}};
  return names;
}

}  // namespace

// Reference coordinates may be "centre": the image centre, known to the caller.
core::Json resolve_centre(const core::Json& j, int image_width, int image_height) {
  core::Json out = j;
  for (const auto& [key, centre] : {std::pair<const char*, double>{"x0_px", 0.5 * (image_width - 1)},
                                    {"y0_px", 0.5 * (image_height - 1)}}) {
    auto it = out.find(key);
    if (it != out.end() && it->is_string() && (*it == "centre" || *it == "center")) *it = centre;
  }
  return out;
}

const char* to_string(FieldKind kind) { return core::enum_name(kind, field_names()); }

FieldKind parse_field_kind(const std::string& text, const std::string& where) {
  return core::parse_enum(text, where, field_names());
}

const core::Fields<FieldSpec>& field_spec_fields() {
  static const core::Fields<FieldSpec> table = [] {
    using F = FieldSpec;
    using core::any_finite;
    core::Fields<F> f;
    const std::string centre = "a number (px) or \"centre\"";
    f.add_enum("kind", &F::kind, field_names(), "Displacement field: uniform, linear shear, tanh band, ...");
    f.add("u0_px", &F::u0_px, "px/frame", "Uniform displacement added to every kind, x").range(any_finite());
    f.add("v0_px", &F::v0_px, "px/frame", "Uniform displacement added to every kind, y").range(any_finite());
    f.add("x0_px", &F::x0_px, "px", "Reference point x (rotation centre, phase origin) or \"centre\"")
        .range(any_finite())
        .expect(centre);
    f.add("y0_px", &F::y0_px, "px", "Reference point y (band centre row, shear zero row) or \"centre\"")
        .range(any_finite())
        .expect(centre);
    f.add("shear_rate", &F::shear_rate, "1/frame", "linear_shear: du/dy").range(any_finite());
    f.add("U_px", &F::U_px, "px/frame", "tanh_band: horizontal offset across the band").range(any_finite());
    f.add("w_px", &F::w_px, "px", "tanh_band: half-width")
        .range(core::open_closed(0, 1e9).hint("the band half-width must be positive"));
    f.add("dilation_px", &F::dilation_px, "px/frame", "tanh_band: rise of the upper part")
        .range(any_finite());
    f.add("angle_deg", &F::angle_deg, "deg/frame", "rotation: angle per frame").range(core::closed(-45, 45));
    f.add("amplitude_px", &F::amplitude_px, "px", "sinusoid: amplitude").range(any_finite());
    f.add("wavelength_px", &F::wavelength_px, "px", "sinusoid: wavelength")
        .range(core::open_closed(0, 1e9).hint("the wavelength must be positive"));
    f.add("wave_angle_deg", &F::wave_angle_deg, "deg", "sinusoid: direction of the wave vector from +x")
        .range(any_finite());
    f.add("polarisation_deg", &F::polarisation_deg, "deg", "sinusoid: direction of the displacement from +x")
        .range(any_finite());
    return f;
  }();
  return table;
}

void FieldSpec::validate(const std::string& where) const { field_spec_fields().validate(*this, where); }

std::string FieldSpec::formula() const {
  std::ostringstream os;
  os.precision(10);
  std::string uni;
  {
    std::ostringstream u;
    u.precision(10);
    u << "(u0, v0) = (" << u0_px << ", " << v0_px << ") px";
    uni = u.str();
  }
  switch (kind) {
    case FieldKind::Uniform:
      os << "u = u0, v = v0; " << uni;
      break;
    case FieldKind::LinearShear:
      os << "u = u0 + g (y - y0), v = v0; g = " << shear_rate << ", y0 = " << y0_px << " px; " << uni;
      break;
    case FieldKind::TanhBand:
      os << "s(y) = (1 - tanh((y - y0)/w))/2, u = u0 + U s(y), v = v0 - D s(y); U = " << U_px
         << " px, w = " << w_px << " px, y0 = " << y0_px << " px, D = " << dilation_px << " px; " << uni;
      break;
    case FieldKind::Rotation:
      os << "x' = c + R(theta) (x - c), d = x' - x + (u0, v0); theta = " << angle_deg
         << " deg (from +x towards +y), c = (" << x0_px << ", " << y0_px << ") px; " << uni;
      break;
    case FieldKind::Sinusoid:
      os << "d = (u0, v0) + A (cos p, sin p) sin(2 pi ((x - x0) cos k + (y - y0) sin k) / L); A = "
         << amplitude_px << " px, L = " << wavelength_px << " px, k = " << wave_angle_deg
         << " deg, p = " << polarisation_deg << " deg, (x0, y0) = (" << x0_px << ", " << y0_px << ") px; "
         << uni;
      break;
  }
  os << "; per frame increment, image axes (x right, y down)";
  return os.str();
}

core::Json to_json(const FieldSpec& f) { return field_spec_fields().to_json(f); }

void from_json(const core::Json& j, FieldSpec& f, const std::string& where, int image_width,
               int image_height) {
  field_spec_fields().read(j.is_object() ? resolve_centre(j, image_width, image_height) : j, f, where);
}

std::pair<double, double> displacement(const FieldSpec& f, double x, double y) {
  double u = f.u0_px, v = f.v0_px;
  switch (f.kind) {
    case FieldKind::Uniform:
      break;
    case FieldKind::LinearShear:
      u += f.shear_rate * (y - f.y0_px);
      break;
    case FieldKind::TanhBand: {
      // s goes from 1 above the band (small y) to 0 below it.
      double s = 0.5 * (1.0 - std::tanh((y - f.y0_px) / f.w_px));
      u += f.U_px * s;
      v -= f.dilation_px * s;
      break;
    }
    case FieldKind::Rotation: {
      double t = f.angle_deg * kPi / 180.0, c = std::cos(t), s = std::sin(t);
      double dx = x - f.x0_px, dy = y - f.y0_px;
      u += (c - 1.0) * dx - s * dy;
      v += s * dx + (c - 1.0) * dy;
      break;
    }
    case FieldKind::Sinusoid: {
      double k = f.wave_angle_deg * kPi / 180.0, p = f.polarisation_deg * kPi / 180.0;
      double phase =
          2.0 * kPi * ((x - f.x0_px) * std::cos(k) + (y - f.y0_px) * std::sin(k)) / f.wavelength_px;
      double a = f.amplitude_px * std::sin(phase);
      u += a * std::cos(p);
      v += a * std::sin(p);
      break;
    }
  }
  return {u, v};
}

core::VectorField truth_on_grid(const FieldSpec& field, const std::vector<double>& xs,
                                const std::vector<double>& ys) {
  core::VectorField vf;
  vf.x = xs;
  vf.y = ys;
  vf.allocate();
  for (std::size_t i = 0; i < ys.size(); ++i)
    for (std::size_t j = 0; j < xs.size(); ++j) {
      auto [u, v] = displacement(field, xs[j], ys[i]);
      vf.u[vf.index(i, j)] = u;
      vf.v[vf.index(i, j)] = v;
    }
  vf.length_unit = "px";
  vf.time_unit = "frame";
  return vf;
}

std::vector<core::VectorField> cumulative_on_grid(const FieldSpec& field, const std::vector<double>& xs,
                                                  const std::vector<double>& ys, int n_frames) {
  std::vector<core::VectorField> out;
  if (n_frames < 1) return out;
  core::VectorField vf;
  vf.x = xs;
  vf.y = ys;
  vf.allocate();
  vf.length_unit = "px";
  vf.time_unit = "frame";
  // Current positions of the material points that start at the nodes.
  std::vector<double> px(vf.size()), py(vf.size());
  for (std::size_t i = 0; i < ys.size(); ++i)
    for (std::size_t j = 0; j < xs.size(); ++j) {
      px[vf.index(i, j)] = xs[j];
      py[vf.index(i, j)] = ys[i];
    }
  out.push_back(vf);  // frame 0: zero
  for (int k = 1; k < n_frames; ++k) {
    for (std::size_t n = 0; n < px.size(); ++n) {
      auto [u, v] = displacement(field, px[n], py[n]);
      px[n] += u;
      py[n] += v;
    }
    for (std::size_t i = 0; i < ys.size(); ++i)
      for (std::size_t j = 0; j < xs.size(); ++j) {
        std::size_t n = vf.index(i, j);
        vf.u[n] = px[n] - xs[j];
        vf.v[n] = py[n] - ys[i];
      }
    out.push_back(vf);
  }
  return out;
}

}  // namespace shearlab::synth
