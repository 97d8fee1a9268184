#include "ctol/aircraft.hpp"

#include <cmath>
#include <fstream>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/errors.hpp"

namespace ctol {
namespace {

enum class Range { positive, nonzero, negative, any };

struct Field {
  const char* key;
  SourcedValue AircraftData::*member;
  Range range;
};

// One table drives validation, reading and writing, so the three can never disagree.
constexpr Field kFields[] = {
    {"mass_kg", &AircraftData::mass_kg, Range::positive},
    {"wing_area_m2", &AircraftData::wing_area_m2, Range::positive},
    {"mean_chord_m", &AircraftData::mean_chord_m, Range::positive},
    {"pitch_inertia_kgm2", &AircraftData::pitch_inertia_kgm2, Range::positive},
    {"air_density_kgpm3", &AircraftData::air_density_kgpm3, Range::positive},
    {"gravity_mps2", &AircraftData::gravity_mps2, Range::positive},
    {"CL0", &AircraftData::CL0, Range::any},
    {"CL_alpha", &AircraftData::CL_alpha, Range::positive},
    // eps = 0 removes the elevator lift: the transform (13) divides by eps.
    {"CL_delta_e", &AircraftData::CL_delta_e, Range::nonzero},
    {"CD0", &AircraftData::CD0, Range::positive},
    {"induced_drag_factor", &AircraftData::induced_drag_factor, Range::positive},
    {"Cm0", &AircraftData::Cm0, Range::any},
    {"Cm_alpha", &AircraftData::Cm_alpha, Range::any},
    {"Cm_q", &AircraftData::Cm_q, Range::any},
    {"Cm_alphadot", &AircraftData::Cm_alphadot, Range::any},
    {"Cm_delta_e", &AircraftData::Cm_delta_e, Range::nonzero},
};

const char* describe(Range range) {
  switch (range) {
    case Range::positive:
      return "must be > 0";
    case Range::nonzero:
      return "must be != 0";
    case Range::negative:
      return "must be < 0";
    case Range::any:
      break;
  }
  return "";
}

bool in_range(double value, Range range) {
  switch (range) {
    case Range::positive:
      return value > 0.0;
    case Range::nonzero:
      return value != 0.0;
    case Range::negative:
      return value < 0.0;
    case Range::any:
      return true;
  }
  return true;
}

}  // namespace

void validate(const AircraftData& aircraft) {
  for (const Field& field : kFields) {
    const double value = (aircraft.*field.member).value;
    if (!std::isfinite(value)) {
      throw InputError(fmt::format("aircraft '{}': field '{}' is not finite ({})", aircraft.name,
                                   field.key, value));
    }
    if (!in_range(value, field.range)) {
      throw InputError(fmt::format("aircraft '{}': field '{}' = {} is out of range: {}",
                                   aircraft.name, field.key, value, describe(field.range)));
    }
  }
}

// Definitions after eq (5), derived from L = qS(CL0 + CL_alpha a + CL_de de),
// M = qS cbar (Cm0 + Cm_alpha a + Cm_de de + cbar/(2V) (Cm_q q + Cm_alphadot alphadot)),
// alphadot = q - gammadot, m V gammadot = L + T sin(alpha) - m g cos(gamma): solving for de and
// L gives eps0 = CL_de / (cbar (Cm_de - cbar CL_de Cm_alphadot rho S / 4m)) as printed, K1, K2
// as printed, and CL~ = (1 + K1) CL - eps0 cbar Cm (the printed "+" is a sign slip).
EliminatedAerodynamics eliminate_elevator(const AircraftData& a) {
  const double rho = a.air_density_kgpm3.value;
  const double S = a.wing_area_m2.value;
  const double m = a.mass_kg.value;
  const double cbar = a.mean_chord_m.value;
  EliminatedAerodynamics e;
  const double denominator =
      a.Cm_delta_e.value - cbar * a.CL_delta_e.value * a.Cm_alphadot.value * rho * S / (4.0 * m);
  if (denominator == 0.0) {
    throw InputError(fmt::format(
        "aircraft '{}': Cm_delta_e - cbar CL_delta_e Cm_alphadot rho S / 4m is zero: the "
        "elevator cannot be eliminated",
        a.name));
  }
  e.eps0 = a.CL_delta_e.value / (cbar * denominator);
  e.K1 = e.eps0 * cbar * cbar * a.Cm_alphadot.value * rho * S / (4.0 * m);
  e.K2 = e.eps0 * cbar * cbar * rho * S * (a.Cm_q.value + a.Cm_alphadot.value) / 4.0;
  e.CL0_tilde = (1.0 + e.K1) * a.CL0.value - e.eps0 * cbar * a.Cm0.value;
  e.CL_alpha_tilde = (1.0 + e.K1) * a.CL_alpha.value - e.eps0 * cbar * a.Cm_alpha.value;
  return e;
}

ScaledModel scale(const AircraftData& a) {
  validate(a);
  const EliminatedAerodynamics e = eliminate_elevator(a);
  if (!(e.CL0_tilde > 0.0)) {
    // c = CL_alpha~ / CL0~ in eq (9) needs a positive trimmed zero-alpha lift.
    throw InputError(fmt::format(
        "aircraft '{}': (1 + K1) CL0 - eps0 cbar Cm0 = {} must be > 0 (fields 'CL0', 'Cm0')",
        a.name, e.CL0_tilde));
  }
  const double rho = a.air_density_kgpm3.value;
  const double S = a.wing_area_m2.value;
  const double m = a.mass_kg.value;
  const double g = a.gravity_mps2.value;
  const double K = a.induced_drag_factor.value;
  ScaledModel s;
  s.g = g;
  s.a_l = rho * g * S * e.CL0_tilde / (2.0 * m);
  s.a_d = rho * g * S * a.CD0.value / (2.0 * m);
  s.c = e.CL_alpha_tilde / e.CL0_tilde;
  s.b = K * e.CL0_tilde * e.CL0_tilde / a.CD0.value;
  s.K1 = e.K1;
  s.K2_over_m = e.K2 / m;
  s.K3 = 2.0 * m * K / (rho * g * S);
  s.eps = e.eps0 * a.pitch_inertia_kgm2.value / (m * g);
  return s;
}

AircraftData dc8_default() {
  const std::string teper = "Teper, NASA CR-96008 (1969), DC-8 as transcribed in public models";
  const std::string calibrated = "calibrated to ";
  AircraftData a;
  a.name = "DC-8 (suite default)";
  a.mass_kg = {86182.55, "190,000 lb; " + teper};
  a.wing_area_m2 = {241.548, "2600 ft^2; " + teper};
  a.mean_chord_m = {7.0104, "23 ft; " + teper};
  a.pitch_inertia_kgm2 = {3.986e6, "2.94e6 slug ft^2; " + teper};
  a.air_density_kgpm3 = {1.225, "ISA sea level"};
  a.gravity_mps2 = {9.80665, "standard gravity (ISO 80000-3)"};
  a.CL_alpha = {4.0, "wing-body lift slope, about 4 /rad; " + teper};
  a.CD0 = {0.03, "wing-body parasite drag, about 0.03; " + teper};
  a.induced_drag_factor = {0.05109,
                           "1/(pi e AR), span 142.3 ft (Teper 1969 as transcribed), "
                           "AR = 7.788, Oswald e = 0.80 assumed"};
  a.Cm0 = {-0.0711,
           "wing-body Cm at zero alpha, CmW0 of the Wolfram System Modeler DouglasDC8 model (after "
           "Teper 1969)"};
  a.Cm_q = {-14.0,
            "assumed: a typical swept-wing jet-transport value, no DC-8 source found; sets a44 and "
            "K1, K2"};
  a.Cm_alphadot = {-4.0,
                   "assumed: a typical swept-wing jet-transport value, no DC-8 source found; sets "
                   "a44 and K1, K2"};
  a.Cm_delta_e = {-1.0,
                  "assumed: a typical jet-transport elevator value, no DC-8 source found; with "
                  "CL_delta_e it sets eps"};
  a.CL_delta_e = {0.0, calibrated + "eps = -0.23 (paper, nominal)"};
  a.Cm_alpha = {0.0, calibrated +
                         "zero-dynamics coefficient A(3,2) = 42.64 1/s^2 at 130 m/s "
                         "(RECONSTRUCTION section 3)"};
  a.CL0 = {0.0, calibrated + "level trim pitch 0.0227 rad at 130 m/s (paper, Fig 6 text)"};
  // Values printed by calibrate() (calibration.cpp) from this data set, to 10 digits;
  // tests/test_calibration.cpp re-runs the calibration and checks they agree.
  a.CL_delta_e.value = 0.3390894347;
  a.Cm_alpha.value = -2.203641073;
  a.CL0.value = 0.2874927395;
  return a;
}

// ---- JSON --------------------------------------------------------------------------------------

AircraftData aircraft_from_json(const nlohmann::json& document, std::string_view where) {
  if (!document.is_object()) {
    throw InputError(fmt::format("{}: the document must be a JSON object", where));
  }
  AircraftData a;
  std::set<std::string> known = {"name"};
  for (const Field& field : kFields) known.insert(field.key);
  for (const auto& [key, value] : document.items()) {
    if (!known.contains(key)) {
      throw InputError(fmt::format("{}: unknown key '{}'", where, key));
    }
  }
  if (document.contains("name")) {
    if (!document["name"].is_string()) {
      throw InputError(fmt::format("{}: field 'name' must be a string", where));
    }
    a.name = document["name"].get<std::string>();
  } else {
    a.name = std::string(where);
  }
  for (const Field& field : kFields) {
    if (!document.contains(field.key)) {
      throw InputError(fmt::format("{}: missing key '{}'", where, field.key));
    }
    const nlohmann::json& entry = document[field.key];
    SourcedValue& target = a.*field.member;
    const nlohmann::json* number = &entry;
    if (entry.is_object()) {
      for (const auto& [key, value] : entry.items()) {
        if (key != "value" && key != "source") {
          throw InputError(
              fmt::format("{}: field '{}' has unknown key '{}'", where, field.key, key));
        }
      }
      if (!entry.contains("value")) {
        throw InputError(fmt::format("{}: field '{}' has no 'value'", where, field.key));
      }
      number = &entry["value"];
      if (entry.contains("source")) {
        if (!entry["source"].is_string()) {
          throw InputError(fmt::format("{}: field '{}.source' must be a string", where, field.key));
        }
        target.source = entry["source"].get<std::string>();
      }
    }
    if (!number->is_number()) {
      // JSON has no NaN or Infinity; a string such as "nan" lands here too.
      throw InputError(fmt::format("{}: field '{}' must be a number, got {}", where, field.key,
                                   number->type_name()));
    }
    target.value = number->get<double>();
  }
  validate(a);
  scale(a);  // rejects data the model cannot use before anything runs on it
  return a;
}

AircraftData read_aircraft_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot open aircraft file '{}'", path.string()));
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(
        fmt::format("aircraft file '{}': not valid JSON: {}", path.string(), e.what()));
  }
  try {
    return aircraft_from_json(document, path.string());
  } catch (const InputError& e) {
    const std::string message = e.what();
    if (message.starts_with(path.string())) throw;
    throw InputError(fmt::format("aircraft file '{}': {}", path.string(), message));
  }
}

nlohmann::json to_json(const AircraftData& a) {
  nlohmann::json document;
  document["name"] = a.name;
  for (const Field& field : kFields) {
    const SourcedValue& v = a.*field.member;
    document[field.key] = {{"value", v.value}, {"source", v.source}};
  }
  return document;
}

nlohmann::json to_json(const ScaledModel& s) {
  return {{"a_l", s.a_l}, {"a_d", s.a_d}, {"c", s.c},
          {"b", s.b},     {"K1", s.K1},   {"K2_over_m", s.K2_over_m},
          {"K3", s.K3},   {"eps", s.eps}, {"g", s.g}};
}

}  // namespace ctol
