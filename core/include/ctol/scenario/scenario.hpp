// A scenario: everything one run needs, read from a file (scenarios/*.json, the format in
// docs/extending.md): the aircraft the controller is designed on and the aircraft flown, the
// actuators, the initial state, the command (a registered type and its parameters), the
// duration, the integrator (a registered name and its tolerances) and the specification the run
// is judged by. Read strictly, like an aircraft file: an unknown key, a wrong type, a value out of
// range or a missing field is refused with one line naming its JSON path, before any work.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/model/equation_slips.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/model/turbulence.hpp"
#include "ctol/reference/commands.hpp"
#include "ctol/simulation/simulation.hpp"

namespace ctol {

// A scenario refused: the file, the JSON path and the reason are data.
class ScenarioError : public InputError {
 public:
  ScenarioError(const std::string& file, const std::string& path, const std::string& reason);
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_, path_, reason_;
};

enum class InitialStateKind {
  paper,        // the state printed with Fig 6: (0, V, 0, 0, 0.0227 rad, 0) at the design speed
  trim,         // the flown aircraft's level trim at the command's speed just before t = 0
  exact_start,  // (0, 0, 0, eta_s(0)): the paper's start with the pitch of the stable inversion
  given,        // the numbers of the file
};
const char* to_string(InitialStateKind kind);

struct Scenario {
  std::string name;  // the file's name without ".json"
  std::filesystem::path file;
  std::string description;
  std::string design_aircraft_source;  // "dc8" or the path as the file gives it
  std::string flown_aircraft_source;
  AircraftData design_aircraft;
  AircraftData flown_aircraft;
  // The paper's equations as printed on the controller's side (design_model's slips), set by a
  // program that tests them; none in a file.
  EquationSlips design_slips;
  // Limits: the flown aircraft file's "actuators" section with the scenario's overrides.
  Actuators actuators;
  InitialStateKind initial_state = InitialStateKind::paper;
  State given_initial_state_si = State::Zero();  // InitialStateKind::given, SI
  std::string command_type;
  std::shared_ptr<const nlohmann::json> command_parameters;  // checked, defaults filled in
  std::shared_ptr<const Command> command;
  double duration_s = 0.0;
  std::string integrator;
  std::shared_ptr<const nlohmann::json> integrator_parameters;  // checked, defaults filled in
  OdeOptions ode;
  // The specification the run is judged by: an object, kept as written; its fields are read
  // and checked by the specification (specification.hpp), not here.
  std::shared_ptr<const nlohmann::json> spec;
  // The optional "disturbance": turbulence the flown aircraft meets (intensity none: still air).
  Disturbance disturbance;
  // A wind given in code instead (a falsifier's input signal, wind_signal.hpp); none in a file.
  // A scenario has one or the other: gust_field refuses both.
  std::shared_ptr<const WindField> wind_signal;
};

// A scenario made in code, for a program or study that varies what a file would fix: `aircraft`
// designed on and flown (its `source` names it), ideal actuators, the paper's start, `command`
// flown for `duration_s` by the default integrator (cvode_adams with its default tolerances), a
// specification without limits. The caller changes the fields it needs.
Scenario scenario_in_code(const std::string& name, const AircraftData& aircraft,
                          const std::string& source, std::shared_ptr<const Command> command,
                          double duration_s);

// Reads and checks a scenario file. Paths in it are relative to its folder. Throws ScenarioError
// ("scenario file 'F': command.parameters.height_m: ...") for anything refused.
Scenario read_scenario_file(const std::filesystem::path& file);

// The file parsed strictly (duplicated keys refused) but not checked: for a program that changes
// a field from its command line before scenario_from_json checks the whole.
nlohmann::json read_scenario_document(const std::filesystem::path& file);

// The same from a parsed document; `file` names it in errors and gives the folder of its paths.
Scenario scenario_from_json(const nlohmann::json& document, const std::filesystem::path& file);

// The scenario as resolved (aircraft sources, actuators with their limits, the command's and the
// integrator's parameters with every default), for a results file.
nlohmann::json to_json(const Scenario& scenario);

// The speed the controller is designed for (its trim theta* and the inversion): the command's
// speed at t = 0.
double design_airspeed_mps(const Scenario& scenario);
// The speed of the `trim` start: the command's speed just before t = 0 (the speed step of Fig 2
// starts from 100 m/s and commands 130 m/s).
double start_airspeed_mps(const Scenario& scenario);

// The design aircraft scaled, with the scenario's design slips.
ScaledModel design_model(const Scenario& scenario);
Plant flown_plant(const Scenario& scenario);
// The scenario's wind (null in still air): its wind_signal, or Dryden turbulence at the design
// airspeed, the same realisation flown_plant flies in. InputError when it has both.
std::shared_ptr<const WindField> gust_field(const Scenario& scenario);
// The duration and the integrator of the scenario, the other options their defaults.
SimulationOptions simulation_options(const Scenario& scenario);

// The plant's initial state (scaled). exact_start needs the stable inversion along the command:
// `feedforward` when given, else it is computed on the design model.
State initial_state(const Scenario& scenario, const PitchReference* feedforward = nullptr);

}  // namespace ctol
