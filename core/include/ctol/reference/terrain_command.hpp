// Terrain following: an altitude command that keeps a clearance above a ground profile along a
// straight path at constant speed, smoothed so that z_c and its first four derivatives are
// continuous and known in closed form (the eps = 0 design needs four, the inversion two).
// docs/extending.md, Terrain following.
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/reference/commands.hpp"

namespace ctol {

// Ground heights at increasing distances along the path, linear in between, and flat (the end
// values) beyond both ends.
struct GroundProfile {
  std::vector<double> x_m;
  std::vector<double> ground_m;
  std::string name;  // where it was read from, for describe() and messages
};

// A CSV file with the header `x_m,ground_m` and one row of two finite numbers per line, x
// strictly increasing, at least two rows; blank lines and lines starting with '#' are skipped.
// Throws InputError with one line naming the file and the line of the first fault.
GroundProfile read_ground_profile(const std::filesystem::path& file);

struct TerrainParameters {
  double clearance_m = 150.0;  // height kept above the ground
  double speed_mps = 130.0;    // X_c' = speed, the whole time
  // Half-width w of the smoothing kernel along x: the command is the profile averaged over
  // [x - w, x + w] with the weight (315/256)(1 - u^2)^4, u = (x' - x)/w.
  double smoothing_m = 250.0;
};

// X_c = V t; Z_c(t) = G_w(x0 + V t) + h - (G(x0) + h), with G the profile, G_w its convolution
// with the kernel above, x0 its first point and h the clearance: the command's altitude is
// ground plus clearance, measured from the level flight before the profile (Z = 0 there, as
// the paper's starts are). The convolution of a piecewise-linear G is, per slope change ds_i
// at x_i, ds_i w rho((x - x_i)/w) with rho the kernel integrated twice: a polynomial of degree
// 10, so every derivative is in closed form. The command is level at the speed V before the
// first slope change's reach and after the last (exactly: z_c' = 0 there, as the inversion
// requires); every slope change must lie at least w inside the profile's ends.
class TerrainCommand final : public Command {
 public:
  TerrainCommand(GroundProfile profile, TerrainParameters parameters);
  CommandPoint at(double t) const override;
  // The start and end of the manoeuvre (where the smoothed profile leaves and rejoins level
  // flight). No second derivative jumps there; they bound the inversion's horizon.
  std::vector<double> breakpoints() const override;
  nlohmann::json describe() const override;
  CommandHigherDerivatives higher_derivatives(double t) const override;

  const GroundProfile& profile() const { return profile_; }
  const TerrainParameters& parameters() const { return parameters_; }
  // The ground (the profile itself, unsmoothed) under the point X (m) of the run, in the run's
  // frame: Z_ground(X) = G(x0 + X) - G(x0) - h. The height above ground is Z - Z_ground(X).
  double ground_z_m(double x_m) const;
  // The largest amount by which the smoothed command passes under ground + clearance (where the
  // averaging cuts a crest), in m, at the profile's nodes and on a grid of w/50.
  double largest_cut_m() const;

 private:
  // The smoothed profile G_w and its derivatives d^k/dx^k, k = 0..4, at profile coordinate x.
  std::array<double, 5> smoothed(double x) const;
  double linear(double x) const;  // G
  double slope(double x) const;   // G', right-continuous at the nodes

  GroundProfile profile_;
  TerrainParameters parameters_;
  std::vector<double> kink_x_, kink_slope_change_;  // nodes where G' changes, and by how much
  double datum_m_ = 0.0;                            // G(x0)
};

// The factory the command registry registers as `terrain`. Parameters, strictly: "profile" (a
// CSV path, relative to `base_folder` unless absolute), "clearance_m", "speed_mps" and the
// optional "smoothing_m" (default 250). Unknown keys, wrong types and out-of-range values throw
// InputError naming `where`.key.
std::shared_ptr<const Command> make_terrain_command(const nlohmann::json& parameters,
                                                    const std::filesystem::path& base_folder,
                                                    std::string_view where = "parameters");

}  // namespace ctol
