// Aircraft data, its scaling (definitions after eqs (5) and (10)) and the JSON reader.
#include <cmath>
#include <fstream>
#include <limits>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/aircraft.hpp"
#include "ctol/errors.hpp"
#include "ctol/results_io.hpp"

using namespace ctol;
using Catch::Matchers::Contains;

namespace {

nlohmann::json dc8_json() {
  return to_json(dc8_default());
}

void expect_rejected(const nlohmann::json& document, const std::string& fragment) {
  REQUIRE_THROWS_AS(aircraft_from_json(document, "test.json"), InputError);
  REQUIRE_THROWS_WITH(aircraft_from_json(document, "test.json"), Contains(fragment));
}

}  // namespace

TEST_CASE("aircraft: scaling follows the definitions after eqs (5) and (10)", "[aircraft]") {
  const AircraftData a = dc8_default();
  const ScaledModel s = scale(a);
  const EliminatedAerodynamics e = eliminate_elevator(a);
  const double rho = a.air_density_kgpm3.value, S = a.wing_area_m2.value, m = a.mass_kg.value;
  const double g = a.gravity_mps2.value, cbar = a.mean_chord_m.value;
  CHECK(s.g == g);
  CHECK(s.a_l == Approx(rho * g * S * e.CL0_tilde / (2 * m)).epsilon(1e-14));
  CHECK(s.a_d == Approx(rho * g * S * a.CD0.value / (2 * m)).epsilon(1e-14));
  CHECK(s.c == Approx(e.CL_alpha_tilde / e.CL0_tilde).epsilon(1e-14));
  CHECK(s.K3 == Approx(2 * m * a.induced_drag_factor.value / (rho * g * S)).epsilon(1e-14));
  CHECK(s.eps == Approx(e.eps0 * a.pitch_inertia_kgm2.value / (m * g)).epsilon(1e-14));
  // a_d b = K a_l^2 (2m/(rho g S)) is what makes eq (10) the expansion of eq (5).
  CHECK(s.a_d * s.b == Approx(s.K3 * s.a_l * s.a_l).epsilon(1e-12));
  // Elevator elimination: a stable aircraft (Cm_alpha < 0) with an elevator that costs lift
  // for nose-up moment (eps0 < 0) has a smaller trimmed lift slope than its wing-body.
  CHECK(e.eps0 < 0.0);
  CHECK(e.CL_alpha_tilde < a.CL_alpha.value);
  CHECK(e.CL_alpha_tilde ==
        Approx((1 + e.K1) * a.CL_alpha.value - e.eps0 * cbar * a.Cm_alpha.value).epsilon(1e-14));
  // K1 = kappa/(1 - kappa) with kappa the alphadot coupling: so 1/(1 - kappa) = 1 + K1.
  const double kappa =
      a.CL_delta_e.value / a.Cm_delta_e.value * cbar * a.Cm_alphadot.value * rho * S / (4 * m);
  CHECK(e.K1 == Approx(kappa / (1 - kappa)).epsilon(1e-12));
}

TEST_CASE("aircraft: the default data set says where each number comes from", "[aircraft]") {
  const nlohmann::json document = dc8_json();
  for (const auto& [key, value] : document.items()) {
    if (key == "name") continue;
    INFO(key);
    CHECK(!value["source"].get<std::string>().empty());
  }
}

TEST_CASE("aircraft: JSON round trip and the shipped data file", "[aircraft]") {
  const AircraftData read = aircraft_from_json(dc8_json(), "round trip");
  CHECK(to_json(read) == dc8_json());
  // The shipped example must be the built-in set, so that editing a copy of it is a real start.
  const AircraftData shipped =
      read_aircraft_file(std::string(CTOL_SOURCE_DIR) + "/experiments/aircraft/dc8.json");
  CHECK(to_json(shipped) == dc8_json());
}

TEST_CASE("aircraft: plain numbers are accepted as values", "[aircraft]") {
  nlohmann::json document = dc8_json();
  document["mass_kg"] = 90000.0;
  CHECK(aircraft_from_json(document).mass_kg.value == 90000.0);
}

TEST_CASE("aircraft: each class of bad file is rejected with the field named", "[aircraft]") {
  SECTION("unknown key") {
    nlohmann::json d = dc8_json();
    d["wingspan_m"] = 43.0;
    expect_rejected(d, "unknown key 'wingspan_m'");
  }
  SECTION("unknown key inside a field") {
    nlohmann::json d = dc8_json();
    d["CD0"]["units"] = "none";
    expect_rejected(d, "field 'CD0' has unknown key 'units'");
  }
  SECTION("missing key") {
    nlohmann::json d = dc8_json();
    d.erase("Cm_q");
    expect_rejected(d, "missing key 'Cm_q'");
  }
  SECTION("wrong type") {
    nlohmann::json d = dc8_json();
    d["mass_kg"]["value"] = "heavy";
    expect_rejected(d, "field 'mass_kg' must be a number");
  }
  SECTION("non-finite value") {
    nlohmann::json d = dc8_json();
    d["CL_alpha"]["value"] = std::numeric_limits<double>::quiet_NaN();
    expect_rejected(d, "field 'CL_alpha' is not finite");
    d["CL_alpha"]["value"] = std::numeric_limits<double>::infinity();
    expect_rejected(d, "field 'CL_alpha' is not finite");
  }
  SECTION("values outside their physical range") {
    for (const char* key : {"mass_kg", "wing_area_m2", "mean_chord_m", "pitch_inertia_kgm2",
                            "air_density_kgpm3", "gravity_mps2", "CD0", "induced_drag_factor"}) {
      for (double bad : {0.0, -1.0}) {
        nlohmann::json d = dc8_json();
        d[key]["value"] = bad;
        INFO(key << " = " << bad);
        expect_rejected(d, std::string("field '") + key + "'");
        expect_rejected(d, "must be > 0");
      }
    }
  }
  SECTION("eps == 0: no elevator lift") {
    nlohmann::json d = dc8_json();
    d["CL_delta_e"]["value"] = 0.0;
    expect_rejected(d, "field 'CL_delta_e'");
  }
  SECTION("no trimmed zero-alpha lift") {
    nlohmann::json d = dc8_json();
    d["CL0"]["value"] = -1.0;
    expect_rejected(d, "'CL0'");
  }
}

TEST_CASE("aircraft: a bad file on disk gives one error naming the file", "[aircraft]") {
  const std::string path = "aircraft_test_bad.json";
  write_file_atomically(path, "{ \"mass_kg\": 1e999, ");
  REQUIRE_THROWS_AS(read_aircraft_file(path), InputError);
  REQUIRE_THROWS_WITH(read_aircraft_file(path), Contains(path));
  nlohmann::json d = dc8_json();
  d["mass_kg"]["value"] = -5.0;
  write_json(path, d);
  REQUIRE_THROWS_WITH(read_aircraft_file(path), Contains("mass_kg") && Contains(path));
  std::remove(path.c_str());
  REQUIRE_THROWS_AS(read_aircraft_file("does_not_exist.json"), InputError);
}
