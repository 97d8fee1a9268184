// The terrain-following command: a ground profile smoothed in closed form, its derivatives, its
// level ends, and the strict CSV reader and factory.
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/analysis/flight_quantities.hpp"
#include "ctol/analysis/specification.hpp"
#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/reference/terrain_command.hpp"
#include "temporary_folder.hpp"

using namespace ctol;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

const std::filesystem::path shipped_profile =
    std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios/terrain/ridge_valley.csv";

// A ridge with sharp corners (slope changes 0.1, -0.2, 0.1) at 2, 3.5 and 5 km, flat to 8 km.
GroundProfile corner_profile() {
  return {{0.0, 2000.0, 3500.0, 5000.0, 8000.0}, {0.0, 0.0, 150.0, 0.0, 0.0}, "corners"};
}

// z_c and its four derivatives at t.
std::array<double, 5> derivatives(const TerrainCommand& c, double t) {
  const CommandPoint p = c.at(t);
  const CommandHigherDerivatives h = c.higher_derivatives(t);
  return {p.z, p.z_dot, p.z_ddot, h.z_dddot, h.z_ddddot};
}

void write(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

std::string reader_error(const TemporaryFolder& folder, const std::string& text) {
  const auto file = folder / "profile.csv";
  write(file, text);
  try {
    read_ground_profile(file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("terrain command: z_c and four derivatives are continuous where the pieces meet",
          "[terrain]") {
  const TerrainParameters p{.clearance_m = 100.0, .speed_mps = 130.0, .smoothing_m = 300.0};
  const TerrainCommand command(corner_profile(), p);
  // The largest value of each derivative over the manoeuvre, the scale its jumps are judged by.
  std::array<double, 5> scale{};
  for (double t = 0.0; t < 62.0; t += 0.01) {
    const auto d = derivatives(command, t);
    for (int k = 0; k < 5; ++k) scale[k] = std::max(scale[k], std::abs(d[k]));
  }
  for (int k = 0; k < 5; ++k) REQUIRE(scale[k] > 0.0);
  // Every joint of the polynomial pieces: each corner, and w before and after it.
  for (double corner : {2000.0, 3500.0, 5000.0}) {
    for (double x : {corner - 300.0, corner, corner + 300.0}) {
      const double t = x / 130.0;
      const double delta = 1e-7;
      const auto before = derivatives(command, t - delta), after = derivatives(command, t + delta);
      for (int k = 0; k < 5; ++k) {
        INFO("x = " << x << " m, derivative " << k);
        CHECK(std::abs(after[k] - before[k]) < 1e-5 * scale[k]);
      }
    }
  }
  // At a corner the smoothed slope is the mean of the two sides, and the smoothing reaches w.
  const double at_top = command.at(3500.0 / 130.0).z_dot / 130.0;
  CHECK(at_top == Approx(0.0).margin(1e-12));
  CHECK(command.at(1700.0 / 130.0 + 1e-3).z_ddot > 0.0);
  CHECK(command.at(1700.0 / 130.0 - 1e-3).z_ddot == 0.0);
}

TEST_CASE("terrain command: the analytic derivatives match finite differences", "[terrain]") {
  const TerrainCommand command(read_ground_profile(shipped_profile),
                               {.clearance_m = 150.0, .speed_mps = 130.0, .smoothing_m = 250.0});
  std::array<double, 5> scale{};
  for (double t = 0.0; t < 116.0; t += 0.05) {
    const auto d = derivatives(command, t);
    for (int k = 0; k < 5; ++k) scale[k] = std::max(scale[k], std::abs(d[k]));
  }
  // Central differences err by h^2/6 z^(k+1): about 1e-7 of each derivative's scale here, where
  // the smoothing's time scale w/V is 1.9 s; a wrong closed form errs by its whole size.
  const double h = 5e-4;
  for (double t = 3.0; t < 113.0; t += 1.37) {
    const auto minus = derivatives(command, t - h), plus = derivatives(command, t + h),
               here = derivatives(command, t);
    for (int k = 1; k < 5; ++k) {
      INFO("t = " << t << " s, derivative " << k);
      const double difference = (plus[k - 1] - minus[k - 1]) / (2.0 * h);
      CHECK(std::abs(difference - here[k]) < 1e-6 * scale[k]);
    }
    CHECK(command.at(t).x == Approx(130.0 * t));
    CHECK(command.at(t).x_dot == 130.0);
    CHECK(command.at(t).x_ddot == 0.0);
  }
}

TEST_CASE("terrain command: the closed form is the profile convolved with the kernel",
          "[terrain]") {
  const double w = 300.0;
  const TerrainCommand command(corner_profile(),
                               {.clearance_m = 50.0, .speed_mps = 100.0, .smoothing_m = w});
  // The piecewise-linear profile, averaged by Simpson's rule with (315/256)(1 - u^2)^4.
  auto ground = [](double x) {
    if (x <= 2000.0 || x >= 5000.0) return 0.0;
    return x < 3500.0 ? 0.1 * (x - 2000.0) : 150.0 - 0.1 * (x - 3500.0);
  };
  for (double x : {1750.0, 2000.0, 2222.0, 3400.0, 3500.0, 3650.0, 4900.0, 5200.0}) {
    const int n = 20000;
    double sum = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double u = -1.0 + 2.0 * i / n;
      const double weight = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      sum += weight * 315.0 / 256.0 * std::pow(1.0 - u * u, 4) * ground(x + w * u);
    }
    const double average = sum * (2.0 / n) / 3.0;
    INFO("x = " << x << " m");
    CHECK(command.at(x / 100.0).z == Approx(average).margin(1e-6));
  }
  // The crest, smoothed, lies 63/512 |ds| w below the corner (the kernel integrated twice, at 0).
  CHECK(command.at(35.0).z == Approx(150.0 - 0.2 * w * 63.0 / 512.0).epsilon(1e-12));
  CHECK(command.largest_cut_m() == Approx(0.2 * w * 63.0 / 512.0).epsilon(1e-9));
  CHECK(command.ground_z_m(3500.0) == Approx(150.0 - 50.0));
}

TEST_CASE("terrain command: level flight at the speed before and after, as the inversion needs",
          "[terrain]") {
  const TerrainParameters p{.clearance_m = 150.0, .speed_mps = 130.0, .smoothing_m = 250.0};
  const auto command =
      std::make_shared<const TerrainCommand>(read_ground_profile(shipped_profile), p);
  const std::vector<double> breaks = command->breakpoints();
  REQUIRE(breaks.size() == 2);
  // The first slope change of the shipped profile is at 2 km, the last at 12 km.
  CHECK(breaks[0] == Approx((2000.0 - 250.0) / 130.0));
  CHECK(breaks[1] == Approx((12000.0 + 250.0) / 130.0));
  for (double t : {-50.0, 0.0, breaks[0] - 1e-9, breaks[1] + 1e-9, 200.0}) {
    INFO("t = " << t);
    const CommandPoint c = command->at(t);
    const CommandHigherDerivatives h = command->higher_derivatives(t);
    CHECK(c.z == 0.0);  // the valley returns to the ground level of the start
    CHECK(c.z_dot == 0.0);
    CHECK(c.z_ddot == 0.0);
    CHECK(h.z_dddot == 0.0);
    CHECK(h.z_ddddot == 0.0);
    CHECK(c.x_dot == 130.0);
  }
  CHECK(command->at(breaks[0] + 1.0).z_ddot > 0.0);
  // The stable inversion accepts it (it refuses a command that is not level at both ends).
  CHECK_NOTHROW(InternalDynamics(scale(dc8_default()), command, 130.0));
  const nlohmann::json d = command->describe();
  CHECK(d["type"] == "terrain");
  CHECK(d["clearance_m"] == 150.0);
}

TEST_CASE("terrain command: a slope change within the smoothing width of an end is refused",
          "[terrain]") {
  GroundProfile early = corner_profile();
  early.x_m[1] = 100.0;  // the ridge begins 100 m after the start
  CHECK_THROWS_WITH(
      TerrainCommand(early, {.clearance_m = 100.0, .speed_mps = 130.0, .smoothing_m = 250.0}),
      Contains("slope changes at x = 100 m"));
  CHECK_THROWS_AS(TerrainCommand(corner_profile(),
                                 {.clearance_m = 0.0, .speed_mps = 130.0, .smoothing_m = 1.0}),
                  InputError);
}

TEST_CASE("terrain command: the CSV reader refuses bad files with the file and line", "[terrain]") {
  const TemporaryFolder folder;
  const std::string ok = "# a comment\nx_m,ground_m\n0,0\n1000,5.5\n\n2000,0\n";
  write(folder / "ok.csv", ok);
  const GroundProfile profile = read_ground_profile(folder / "ok.csv");
  CHECK(profile.x_m == std::vector<double>{0.0, 1000.0, 2000.0});
  CHECK(profile.ground_m == std::vector<double>{0.0, 5.5, 0.0});
  CHECK_THAT(reader_error(folder, "x,z\n0,0\n1,1\n"),
             Contains("profile.csv' line 1: the header must be 'x_m,ground_m', not 'x,z'"));
  CHECK_THAT(reader_error(folder, "x_m,ground_m\n0,0\n10\n"),
             Contains("profile.csv' line 3: needs two values"));
  CHECK_THAT(reader_error(folder, "x_m,ground_m\n0,0\n10,1,2\n"),
             Contains("profile.csv' line 3: needs two values"));
  CHECK_THAT(reader_error(folder, "x_m,ground_m\n0,0\n10,high\n"),
             Contains("profile.csv' line 3: ground_m 'high' is not a finite decimal number"));
  CHECK_THAT(reader_error(folder, "x_m,ground_m\n0,0\n10 m,1\n"),
             Contains("profile.csv' line 3: x_m '10 m' is not a finite decimal number"));
  CHECK_THAT(reader_error(folder, "x_m,ground_m\n0,0\nnan,1\n"),
             Contains("line 3: x_m 'nan' is not a finite decimal number"));
  CHECK_THAT(reader_error(folder, "x_m,ground_m\n0,0\n10,1\n10,2\n"),
             Contains("profile.csv' line 4: x_m = 10 is not above the previous 10"));
  CHECK_THAT(reader_error(folder, "x_m,ground_m\n0,0\n"), Contains("needs at least two rows"));
  CHECK_THAT(reader_error(folder, "# nothing\n"), Contains("no header"));
  CHECK_THROWS_WITH(read_ground_profile(folder / "missing.csv"), Contains("missing.csv': cannot"));
}

TEST_CASE("terrain command: numbers are decimal only, and a line is quoted short and escaped",
          "[terrain]") {
  const TemporaryFolder folder;
  for (const char* bad : {"0x10", "inf", "-infinity", "1e400", "0x1p3", "1_000"}) {
    INFO(bad);
    CHECK_THAT(reader_error(folder, std::string("x_m,ground_m\n0,0\n1000,") + bad + "\n"),
               Contains(fmt::format("line 3: ground_m '{}' is not a finite decimal number", bad)));
  }
  CHECK(reader_error(folder, "x_m,ground_m\n-1e3,+2.5\n 1000 ,0.\n").empty());
  const std::string with_nul = reader_error(folder, std::string("x_m,ground_m\n0,0\n1\0x,2\n", 23));
  CHECK_THAT(with_nul, Contains("x_m '1\\x00x' is not a finite decimal number"));
  CHECK(with_nul.find('\0') == std::string::npos);
  // A file that is no profile (binary, or a text of another kind) shows at most a short excerpt.
  std::string binary(4096, '\xff');
  binary[10] = '\x1b';
  const std::string refused = reader_error(folder, binary);
  CHECK_THAT(refused, Contains("the header must be 'x_m,ground_m', not '\\xff"));
  CHECK_THAT(refused, Contains("(4096 bytes)"));
  CHECK(refused.size() < 400);
  CHECK(refused.find('\x1b') == std::string::npos);
  const std::string secret = "root:$6$" + std::string(200, 's') + ":19000:0:99999:7:::";
  const std::string other_file = reader_error(folder, secret + "\nmore\n");
  CHECK(other_file.find(secret) == std::string::npos);
}

TEST_CASE("terrain command: a profile's fault is at command.parameters.profile, with its line",
          "[terrain]") {
  const TemporaryFolder folder;
  write(folder / "bad.csv", "x_m,ground_m\n0,0\n0x10,5\n");
  const nlohmann::json parameters = {
      {"profile", "bad.csv"}, {"clearance_m", 150.0}, {"speed_mps", 130.0}};
  try {
    make_terrain_command(parameters, folder.path(), "command.parameters");
    FAIL("accepted");
  } catch (const ParameterError& e) {
    CHECK(e.path() == "command.parameters.profile");
    CHECK_THAT(e.reason(), Contains("bad.csv' line 3: x_m '0x10' is not a finite decimal number"));
  }
}

TEST_CASE("terrain command: the factory reads its parameters strictly", "[terrain]") {
  const std::filesystem::path base = shipped_profile.parent_path();
  const nlohmann::json good = {{"profile", "ridge_valley.csv"},
                               {"clearance_m", 150.0},
                               {"speed_mps", 130.0},
                               {"smoothing_m", 200.0}};
  const auto command = make_terrain_command(good, base);
  const auto& terrain = dynamic_cast<const TerrainCommand&>(*command);
  CHECK(terrain.parameters().smoothing_m == 200.0);
  CHECK(terrain.profile().x_m.size() == 151);
  CHECK(command->describe()["profile"] == "ridge_valley.csv");
  nlohmann::json without_smoothing = good;
  without_smoothing.erase("smoothing_m");
  CHECK(dynamic_cast<const TerrainCommand&>(*make_terrain_command(without_smoothing, base))
            .parameters()
            .smoothing_m == 250.0);
  auto error = [&](nlohmann::json parameters) {
    try {
      make_terrain_command(parameters, base, "command.parameters");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  nlohmann::json d = good;
  d["height_m"] = 3.0;
  CHECK_THAT(error(d), StartsWith("command.parameters.height_m: unknown key"));
  d = good;
  d.erase("clearance_m");
  CHECK_THAT(error(d), StartsWith("command.parameters.clearance_m: missing"));
  d = good;
  d["speed_mps"] = "fast";
  CHECK_THAT(error(d), StartsWith("command.parameters.speed_mps: must be a number"));
  d = good;
  d["speed_mps"] = -130.0;
  CHECK_THAT(error(d), StartsWith("command.parameters.speed_mps = -130: must be above 0"));
  d = good;
  d["profile"] = 3;
  CHECK_THAT(error(d), StartsWith("command.parameters.profile: must be a string"));
  d = good;
  d["profile"] = "no_such.csv";
  CHECK_THAT(error(d), Contains("no_such.csv': cannot"));
  CHECK_THAT(error(nlohmann::json::array()), StartsWith("command.parameters: must be an object"));
}

TEST_CASE("terrain command: the shipped profile is what its script writes", "[terrain]") {
  const TemporaryFolder folder;
  const std::string script =
      (std::filesystem::path(CTOL_SOURCE_DIR) / "scripts/make-terrain-profile.py").string();
  const std::string out = (folder / "profile.csv").string();
  REQUIRE(std::system(("python3 '" + script + "' '" + out + "'").c_str()) == 0);
  auto text = [](const std::filesystem::path& file) {
    std::ostringstream s;
    s << std::ifstream(file).rdbuf();
    return s.str();
  };
  CHECK(text(out) == text(shipped_profile));
}

// What makes the shipped profile hard, at 130 m/s with ideal actuators: feedback alone lags the
// ridge by about 26 m (so a clearance of 25 m is lost), the feedforward tracks it exactly (only
// the smoothing's 0.73 m cut of the crest is used); and both ask for negative thrust on the
// ridge's far side, which engines at idle cannot give. docs/extending.md, Terrain following.
TEST_CASE("terrain command: the ridge at 25 m clearance defeats feedback alone, not feedforward",
          "[terrain]") {
  const Plant plant(dc8_default());
  const ScaledModel& model = plant.model();
  const TerrainParameters p{.clearance_m = 25.0, .speed_mps = 130.0, .smoothing_m = 250.0};
  const auto command =
      std::make_shared<const TerrainCommand>(read_ground_profile(shipped_profile), p);
  SimulationOptions options;
  options.duration_s = command->breakpoints().back() + 20.0;
  const TrimPoint trim = trim_level_flight(model, 130.0);
  // The lowest height above the (unsmoothed) ground over a run, and its least thrust.
  auto lowest_height = [&](const SimulationResult& r) {
    double lowest = 1e9;
    for (const TrajectorySample& s : r.samples) {
      lowest = std::min(lowest, s.state[state_index::z] * r.g -
                                    command->ground_z_m(s.state[state_index::x] * r.g));
    }
    return lowest;
  };
  const Specification idle_thrust = specification_from_json({{"thrust_to_weight", {{"min", 0.0}}}});

  const TrackingController feedback(model, command, printed_gains_feedback_only(),
                                    std::make_shared<const ConstantPitchReference>(trim.theta));
  const SimulationResult fb = simulate_closed_loop(plant, feedback, trim.state, options);
  INFO("feedback only: lowest height " << lowest_height(fb) << " m");
  CHECK(lowest_height(fb) < -0.5);
  CHECK(lowest_height(fb) > -2.0);

  const auto reference = std::make_shared<const BoundedPitchReference>(
      invert_picard(InternalDynamics(model, command, 130.0)));
  const TrackingController feedforward(model, command, printed_gains_with_feedforward(), reference);
  State start = trim.state;
  start[state_index::theta] = reference->at(0.0).theta;
  start[state_index::theta_dot] = reference->at(0.0).theta_dot;
  const SimulationResult ff = simulate_closed_loop(plant, feedforward, start, options);
  INFO("feedforward: lowest height " << lowest_height(ff) << " m");
  CHECK(tracking_metrics(ff).max_total_error_m < 1e-3);
  CHECK(lowest_height(ff) == Approx(25.0 - command->largest_cut_m()).margin(0.01));

  // The same judged by a specification of the height above the ground.
  const Specification above_ground =
      specification_from_json({{"height_above_ground_m", {{"min", 0.0}}}});
  const SpecificationEvaluation fb_ground = evaluate(above_ground, fb, plant, *command);
  CHECK(fb_ground.verdict == Verdict::fail);
  CHECK(fb_ground.margins[0].margin == Approx(lowest_height(fb)).epsilon(1e-12));
  CHECK(fb_ground.margins[0].worst_time_s > 2000.0 / 130.0);  // on the ridge's rising side
  CHECK(fb_ground.margins[0].worst_time_s < 4500.0 / 130.0);
  const SpecificationEvaluation ff_ground = evaluate(above_ground, ff, plant, *command);
  CHECK(ff_ground.verdict == Verdict::pass);
  CHECK(ff_ground.margins[0].margin == Approx(lowest_height(ff)).epsilon(1e-12));
  // Without the terrain there is no ground to judge by.
  CHECK_THROWS_WITH(evaluate(above_ground, ff, plant),
                    StartsWith("spec.height_above_ground_m: the run's command has no ground"));
  CHECK_THROWS_AS(evaluate(above_ground, ff, plant, NoeManeuver()), InputError);

  for (const SimulationResult* r : {&fb, &ff}) {
    const SpecificationEvaluation e = evaluate(idle_thrust, *r, plant);
    CHECK(e.verdict == Verdict::fail);
    CHECK(e.margins[0].margin < -0.03);
    // On the far side of the ridge (x from the crest at 4.5 km to the valley at 7 km), where the
    // ground falls at up to 9 degrees.
    CHECK(e.margins[0].worst_time_s > 4500.0 / 130.0);
    CHECK(e.margins[0].worst_time_s < 7000.0 / 130.0);
  }
}
