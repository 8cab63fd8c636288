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

void check_finite(const std::string& name, double value) {
  core::check(std::isfinite(value), name, value, "a finite number");
}

// Reads a reference coordinate: a number or "centre" (the image centre).
void read_centre(core::JsonReader& r, const std::string& key, double& value, double centre) {
  core::Json raw;
  bool present = r.has(key);
  r.get(key, raw);
  if (!present) return;
  if (raw.is_string() && (raw.get<std::string>() == "centre" || raw.get<std::string>() == "center")) {
    value = centre;
  } else if (raw.is_number()) {
    value = raw.get<double>();
  } else {
    throw ConfigError(r.qualified(key) + " = " + core::to_message(raw) +
                      " has the wrong type: expected a number (px) or \"centre\"");
  }
}

}  // namespace

const char* to_string(FieldKind kind) { return core::enum_name(kind, field_names()); }

FieldKind parse_field_kind(const std::string& text, const std::string& where) {
  return core::parse_enum(text, where, field_names());
}

void FieldSpec::validate(const std::string& where) const {
  const std::string p = where + ".";
  for (auto [name, value] :
       std::vector<std::pair<const char*, double>>{{"u0_px", u0_px},
                                                   {"v0_px", v0_px},
                                                   {"x0_px", x0_px},
                                                   {"y0_px", y0_px},
                                                   {"shear_rate", shear_rate},
                                                   {"U_px", U_px},
                                                   {"dilation_px", dilation_px},
                                                   {"amplitude_px", amplitude_px},
                                                   {"wave_angle_deg", wave_angle_deg},
                                                   {"polarisation_deg", polarisation_deg}})
    check_finite(p + name, value);
  core::check_range(p + "w_px", w_px, 0.0, 1e9, false, true, "the band half-width must be positive");
  core::check_range(p + "angle_deg", angle_deg, -45.0, 45.0);
  core::check_range(p + "wavelength_px", wavelength_px, 0.0, 1e9, false, true,
                    "the wavelength must be positive");
}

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

core::Json to_json(const FieldSpec& f) {
  core::Json j;
  j["kind"] = to_string(f.kind);
  j["u0_px"] = f.u0_px;
  j["v0_px"] = f.v0_px;
  j["x0_px"] = f.x0_px;
  j["y0_px"] = f.y0_px;
  j["shear_rate"] = f.shear_rate;
  j["U_px"] = f.U_px;
  j["w_px"] = f.w_px;
  j["dilation_px"] = f.dilation_px;
  j["angle_deg"] = f.angle_deg;
  j["amplitude_px"] = f.amplitude_px;
  j["wavelength_px"] = f.wavelength_px;
  j["wave_angle_deg"] = f.wave_angle_deg;
  j["polarisation_deg"] = f.polarisation_deg;
  return j;
}

void from_json(const core::Json& j, FieldSpec& f, const std::string& where, int image_width,
               int image_height) {
  if (!j.is_object()) throw ConfigError(where + " must be a JSON object, got " + core::to_message(j));
  core::JsonReader r(j, where);
  r.get_enum("kind", f.kind,
             [](const std::string& t, const std::string& w) { return parse_field_kind(t, w); });
  r.get("u0_px", f.u0_px);
  r.get("v0_px", f.v0_px);
  read_centre(r, "x0_px", f.x0_px, 0.5 * (image_width - 1));
  read_centre(r, "y0_px", f.y0_px, 0.5 * (image_height - 1));
  r.get("shear_rate", f.shear_rate);
  r.get("U_px", f.U_px);
  r.get("w_px", f.w_px);
  r.get("dilation_px", f.dilation_px);
  r.get("angle_deg", f.angle_deg);
  r.get("amplitude_px", f.amplitude_px);
  r.get("wavelength_px", f.wavelength_px);
  r.get("wave_angle_deg", f.wave_angle_deg);
  r.get("polarisation_deg", f.polarisation_deg);
  r.finish();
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
