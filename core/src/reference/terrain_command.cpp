#include "ctol/reference/terrain_command.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/input_text.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/results/input_file_limits.hpp"

namespace ctol {

namespace {

// ---- the kernel (315/256)(1 - u^2)^4 on [-1, 1] and its integrals, in u = (x - x_i)/w --------
// Of degree 8, so that its second derivative (z_c'''' of the command) is continuous where it
// meets zero at u = +-1; the lowest power of (1 - u^2) that does so is 3, the 4th makes z_c^(5)
// continuous too.
constexpr double kernel_scale = 315.0 / 256.0;

double kernel(double u) {
  const double a = 1.0 - u * u;
  return kernel_scale * a * a * a * a;
}
double kernel_d1(double u) {
  const double a = 1.0 - u * u;
  return -8.0 * kernel_scale * u * a * a * a;
}
double kernel_d2(double u) {
  const double a = 1.0 - u * u;
  return -8.0 * kernel_scale * a * a * (1.0 - 7.0 * u * u);
}
// The kernel's integral from -1 (a smooth step from 0 to 1), minus the unit step at 0.
double step_correction(double u) {
  const double u2 = u * u;
  const double odd =
      u * (1.0 + u2 * (-4.0 / 3.0 + u2 * (6.0 / 5.0 + u2 * (-4.0 / 7.0 + u2 / 9.0))));
  return 0.5 + kernel_scale * odd - (u >= 0.0 ? 1.0 : 0.0);
}
// The step integrated from -1 (the ramp max(u, 0) smoothed), minus the ramp: 63/512 at u = 0,
// zero for |u| >= 1.
double ramp_correction(double u) {
  const double u2 = u * u;
  const double even = u2 * (0.5 + u2 * (-1.0 / 3.0 + u2 * (0.2 + u2 * (-1.0 / 14.0 + u2 / 90.0))));
  return 63.0 / 512.0 + kernel_scale * even - 0.5 * std::abs(u);
}

std::string quoted_path(const std::filesystem::path& file) {
  return quoted_excerpt(file.string(), kMaxQuotedPathChars);
}

std::string where_in(const std::filesystem::path& file, std::size_t line) {
  return fmt::format("{} line {}", quoted_path(file), line);
}

double parse_number(const std::string& text, const std::filesystem::path& file, std::size_t line,
                    const char* column) {
  const std::optional<double> value = strict_decimal(text);
  if (!value) {
    throw InputError(fmt::format("{}: {} {} is not a finite decimal number", where_in(file, line),
                                 column, quoted_excerpt(text)));
  }
  return *value;
}

}  // namespace

GroundProfile read_ground_profile(const std::filesystem::path& file) {
  std::error_code error;
  const auto size = std::filesystem::file_size(file, error);
  if (error)
    throw InputError(fmt::format("{}: cannot read ({})", quoted_path(file), error.message()));
  if (size > kMaxInputFileBytes) throw InputError(fmt::format("{}: over 1 MiB", quoted_path(file)));
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot open", quoted_path(file)));
  GroundProfile profile;
  profile.name = file.filename().string();
  std::string text;
  std::size_t line = 0;
  bool header = false;
  while (std::getline(in, text)) {
    ++line;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.find_first_not_of(" \t") == std::string::npos || text.front() == '#') continue;
    if (!header) {
      if (text != "x_m,ground_m") {
        throw InputError(fmt::format("{}: the header must be 'x_m,ground_m', not {}",
                                     where_in(file, line), quoted_excerpt(text)));
      }
      header = true;
      continue;
    }
    const std::size_t comma = text.find(',');
    if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos) {
      throw InputError(fmt::format("{}: needs two values 'x_m,ground_m', not {}",
                                   where_in(file, line), quoted_excerpt(text)));
    }
    const double x = parse_number(text.substr(0, comma), file, line, "x_m");
    const double z = parse_number(text.substr(comma + 1), file, line, "ground_m");
    if (!profile.x_m.empty() && !(x > profile.x_m.back())) {
      throw InputError(fmt::format("{}: x_m = {} is not above the previous {}",
                                   where_in(file, line), x, profile.x_m.back()));
    }
    profile.x_m.push_back(x);
    profile.ground_m.push_back(z);
  }
  if (!header) throw InputError(fmt::format("{}: no header 'x_m,ground_m'", quoted_path(file)));
  if (profile.x_m.size() < 2) {
    throw InputError(
        fmt::format("{}: needs at least two rows, has {}", quoted_path(file), profile.x_m.size()));
  }
  return profile;
}

TerrainCommand::TerrainCommand(GroundProfile profile, TerrainParameters parameters)
    : profile_(std::move(profile)), parameters_(parameters) {
  const auto& x = profile_.x_m;
  const auto& g = profile_.ground_m;
  if (x.size() < 2 || g.size() != x.size()) {
    throw InputError(fmt::format("terrain profile {}: needs at least two points of x and ground",
                                 quoted_path(profile_.name)));
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(g[i]) || (i > 0 && !(x[i] > x[i - 1]))) {
      throw InputError(
          fmt::format("terrain profile {}: point {} must be finite with x above the previous",
                      quoted_path(profile_.name), i));
    }
  }
  auto require_positive = [](double value, const char* name) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw InputError(fmt::format("terrain command: {} = {} must be positive", name, value));
    }
  };
  require_positive(parameters_.clearance_m, "clearance_m");
  require_positive(parameters_.speed_mps, "speed_mps");
  require_positive(parameters_.smoothing_m, "smoothing_m");
  const double w = parameters_.smoothing_m;
  double previous_slope = 0.0;  // flat before the first point
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double next_slope = i + 1 < x.size() ? (g[i + 1] - g[i]) / (x[i + 1] - x[i]) : 0.0;
    if (next_slope != previous_slope) {
      if (x[i] < x.front() + w || x[i] > x.back() - w) {
        throw InputError(fmt::format(
            "terrain profile {}: the slope changes at x = {} m, within the smoothing half-width "
            "{} m of an end ({} to {} m): the profile must begin and end flat for at least that",
            quoted_path(profile_.name), x[i], w, x.front(), x.back()));
      }
      kink_x_.push_back(x[i]);
      kink_slope_change_.push_back(next_slope - previous_slope);
    }
    previous_slope = next_slope;
  }
  datum_m_ = g.front();
}

double TerrainCommand::linear(double x) const {
  const auto& xs = profile_.x_m;
  const auto& g = profile_.ground_m;
  if (x <= xs.front()) return g.front();
  if (x >= xs.back()) return g.back();
  const std::size_t i = std::upper_bound(xs.begin(), xs.end(), x) - xs.begin() - 1;
  return g[i] + (g[i + 1] - g[i]) * (x - xs[i]) / (xs[i + 1] - xs[i]);
}

double TerrainCommand::slope(double x) const {
  const auto& xs = profile_.x_m;
  const auto& g = profile_.ground_m;
  if (x < xs.front() || x >= xs.back()) return 0.0;
  const std::size_t i = std::upper_bound(xs.begin(), xs.end(), x) - xs.begin() - 1;
  return (g[i + 1] - g[i]) / (xs[i + 1] - xs[i]);
}

// G_w = G + sum over the slope changes within w of ds_i w ramp_correction(u_i): far from a
// slope change the profile is linear and its average is itself, so only the near ones add.
std::array<double, 5> TerrainCommand::smoothed(double x) const {
  const double w = parameters_.smoothing_m;
  std::array<double, 5> d{linear(x), slope(x), 0.0, 0.0, 0.0};
  const auto first = std::lower_bound(kink_x_.begin(), kink_x_.end(), x - w);
  for (auto it = first; it != kink_x_.end() && *it < x + w; ++it) {
    const double ds = kink_slope_change_[it - kink_x_.begin()];
    const double u = (x - *it) / w;
    d[0] += ds * w * ramp_correction(u);
    d[1] += ds * step_correction(u);
    d[2] += ds * kernel(u) / w;
    d[3] += ds * kernel_d1(u) / (w * w);
    d[4] += ds * kernel_d2(u) / (w * w * w);
  }
  return d;
}

CommandPoint TerrainCommand::at(double t) const {
  const double v = parameters_.speed_mps;
  const std::array<double, 5> d = smoothed(profile_.x_m.front() + v * t);
  CommandPoint c;
  c.x = v * t;
  c.x_dot = v;
  c.z = d[0] - datum_m_;
  c.z_dot = v * d[1];
  c.z_ddot = v * v * d[2];
  return c;
}

CommandHigherDerivatives TerrainCommand::higher_derivatives(double t) const {
  const double v = parameters_.speed_mps;
  const std::array<double, 5> d = smoothed(profile_.x_m.front() + v * t);
  CommandHigherDerivatives c;
  c.z_dddot = v * v * v * d[3];
  c.z_ddddot = v * v * v * v * d[4];
  return c;
}

std::vector<double> TerrainCommand::breakpoints() const {
  if (kink_x_.empty()) return {};
  const double x0 = profile_.x_m.front(), w = parameters_.smoothing_m, v = parameters_.speed_mps;
  return {(kink_x_.front() - w - x0) / v, (kink_x_.back() + w - x0) / v};
}

double TerrainCommand::ground_z_m(double x_m) const {
  return linear(profile_.x_m.front() + x_m) - datum_m_ - parameters_.clearance_m;
}

double TerrainCommand::largest_cut_m() const {
  const double step = parameters_.smoothing_m / 50.0;
  double cut = 0.0;
  const double x0 = profile_.x_m.front();
  const auto steps = static_cast<std::size_t>((profile_.x_m.back() - x0) / step);
  for (std::size_t i = 0; i <= steps; ++i) {
    cut = std::max(cut, linear(x0 + i * step) - smoothed(x0 + i * step)[0]);
  }
  // A crest's cut is largest at its corner, a node.
  for (double x : profile_.x_m) cut = std::max(cut, linear(x) - smoothed(x)[0]);
  return cut;
}

nlohmann::json TerrainCommand::describe() const {
  const std::vector<double> breaks = breakpoints();
  return {{"type", "terrain"},
          {"equation",
           "Z_c = G_w(x0 + V t) + h - (G(x0) + h), G_w the profile averaged with the weight "
           "(315/256)(1 - u^2)^4 over x +- w"},
          {"profile", profile_.name},
          {"points", profile_.x_m.size()},
          {"clearance_m", parameters_.clearance_m},
          {"speed_mps", parameters_.speed_mps},
          {"smoothing_m", parameters_.smoothing_m},
          {"ground_at_start_m", datum_m_},
          {"manoeuvre_s", breaks},
          {"largest_cut_m", largest_cut_m()}};
}

namespace {

double positive_parameter(const nlohmann::json& parameters, std::string_view where, const char* key,
                          double high) {
  const std::string path = fmt::format("{}.{}", where, key);
  if (!parameters.contains(key)) throw InputError(fmt::format("{}: missing", path));
  const nlohmann::json& value = parameters[key];
  if (!value.is_number()) {
    throw InputError(fmt::format("{}: must be a number, not {}", path, value.type_name()));
  }
  const double x = value.get<double>();
  if (!(x > 0.0) || !(x <= high)) {
    throw InputError(fmt::format("{} = {}: must be above 0 and at most {}", path, x, high));
  }
  return x;
}

}  // namespace

std::shared_ptr<const Command> make_terrain_command(const nlohmann::json& parameters,
                                                    const std::filesystem::path& base_folder,
                                                    std::string_view where) {
  if (!parameters.is_object()) {
    throw InputError(fmt::format("{}: must be an object, not {}", where, parameters.type_name()));
  }
  for (const auto& [key, value] : parameters.items()) {
    if (key != "profile" && key != "clearance_m" && key != "speed_mps" && key != "smoothing_m") {
      throw InputError(fmt::format(
          "{}.{}: unknown key (known: 'profile', 'clearance_m', 'speed_mps', 'smoothing_m')", where,
          key));
    }
  }
  if (!parameters.contains("profile")) throw InputError(fmt::format("{}.profile: missing", where));
  if (!parameters["profile"].is_string()) {
    throw InputError(fmt::format("{}.profile: must be a string (a CSV path), not {}", where,
                                 parameters["profile"].type_name()));
  }
  TerrainParameters p;
  p.clearance_m = positive_parameter(parameters, where, "clearance_m", 1e4);
  p.speed_mps = positive_parameter(parameters, where, "speed_mps", 1000.0);
  if (parameters.contains("smoothing_m")) {
    p.smoothing_m = positive_parameter(parameters, where, "smoothing_m", 1e5);
  }
  const std::filesystem::path profile_path(parameters["profile"].get<std::string>());
  const std::filesystem::path file =
      profile_path.is_absolute() ? profile_path : base_folder / profile_path;
  GroundProfile profile;
  try {
    profile = read_ground_profile(file);
  } catch (const InputError& e) {
    throw ParameterError(fmt::format("{}.profile", where), e.what());
  }
  profile.name = profile_path.generic_string();
  return std::make_shared<const TerrainCommand>(std::move(profile), p);
}

}  // namespace ctol
