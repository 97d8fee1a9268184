// The sweep engine and the two studies built on it: classes, deterministic randomness, threads,
// restarts, shards and merging, perturbed aircraft, and the classes of known envelope cells.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/analysis/specification.hpp"
#include "ctol/controllers/controller_registry.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/model/perturbation.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/studies/envelope_study.hpp"
#include "ctol/studies/robustness_study.hpp"
#include "ctol/sweep/sweep.hpp"

using namespace ctol;
using nlohmann::json;

namespace {

// A folder of its own for each test of each process (ctest -j runs tests side by side).
std::filesystem::path scratch(const std::string& name) {
  const auto folder = std::filesystem::temp_directory_path() /
                      fmt::format("ctol_test_sweep_{}_{}", ::getpid(), name);
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  return folder;
}

std::string contents(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// What two runs' results files must share: every byte, except metrics.json's provenance block
// (its date and command line name the run), which must be there.
std::string comparable(const std::filesystem::path& path) {
  if (path.filename() != "metrics.json") return contents(path);
  const nlohmann::json document = nlohmann::json::parse(contents(path));
  CHECK(document.contains(ctol::kProvenanceKey));
  return ctol::without_provenance(document).dump(2) + "\n";
}

// A cheap study with random rows; it can crash at one case (which is not part of its
// settings, so a crashed and a healthy one share the partial file).
class ToyStudy final : public SweepStudy {
 public:
  ToyStudy(std::size_t cases, std::uint64_t seed, long crash_at = -1)
      : cases_(cases), seed_(seed), crash_at_(crash_at) {}
  std::string name() const override { return "toy"; }
  json settings() const override { return {{"cases", cases_}, {"seed", seed_}}; }
  std::size_t case_count() const override { return cases_; }
  json compute_row(std::size_t index) const override {
    if (static_cast<long>(index) == crash_at_) throw std::runtime_error("crash");
    CaseRandom random(seed_, index);
    // An uneven cost, so that threads finish out of order.
    std::this_thread::sleep_for(std::chrono::microseconds(random.next() % 300));
    return {{"index", index}, {"u", random.uniform()}, {"z", random.normal()}};
  }
  std::string table_file() const override { return "toy.csv"; }
  std::string table(const std::vector<json>& rows) const override {
    std::string text = "index,u,z\n";
    for (const json& r : rows) {
      text += fmt::format("{},{},{}\n", r["index"].get<std::size_t>(), r["u"].get<double>(),
                          r["z"].get<double>());
    }
    return text;
  }
  json summary(const std::vector<json>& rows) const override {
    double sum = 0.0;
    for (const json& r : rows) sum += r["z"].get<double>();
    return {{"rows", rows.size()}, {"sum_z", sum}};
  }

 private:
  std::size_t cases_;
  std::uint64_t seed_;
  long crash_at_;
};

std::string dump(const std::vector<json>& rows) {
  std::string text;
  for (const json& r : rows) text += r.dump() + "\n";
  return text;
}

}  // namespace

TEST_CASE("sweep: run classes by name, and the failures of a simulation mapped onto them",
          "[sweep]") {
  for (const RunClass c : all_run_classes()) CHECK(run_class_from_string(to_string(c)) == c);
  CHECK_THROWS_AS(run_class_from_string("crashed"), InputError);
  CHECK(run_class_of(SimulationFailure::diverged) == RunClass::diverged);
  CHECK(run_class_of(SimulationFailure::integrator) == RunClass::diverged);
  CHECK(run_class_of(SimulationFailure::transform_infeasible) == RunClass::transform_infeasible);
}

TEST_CASE("sweep: a run class and a verdict are one set of run endings, named alike where shared",
          "[sweep]") {
  // Each ending is a run class or a verdict, and every run class and verdict is an ending.
  for (const RunEnding ending : all_run_endings()) {
    std::size_t classes = 0, verdicts = 0;
    for (const RunClass c : all_run_classes()) classes += ending_of(c) == ending ? 1 : 0;
    for (const Verdict v : all_verdicts()) verdicts += ending_of(v) == ending ? 1 : 0;
    INFO(to_string(ending));
    CHECK(classes <= 1);
    CHECK(verdicts <= 1);
    CHECK(classes + verdicts >= 1);
  }
  // The failure classes both have are named alike; the judged ones by their file's words.
  for (const RunClass c : all_run_classes()) {
    for (const Verdict v : all_verdicts()) {
      if (ending_of(c) != ending_of(v) || !is_failure_class(ending_of(c))) continue;
      CHECK(std::string(to_string(c)) == to_string(v));
      CHECK(std::string(to_string(c)) == to_string(ending_of(c)));
    }
  }
  CHECK(ending_of(RunClass::ok) == ending_of(Verdict::pass));
  CHECK(ending_of(RunClass::actuator_limits_exceeded) == ending_of(Verdict::fail));
  CHECK(std::string(to_string(RunClass::ok)) == "ok");
  CHECK(std::string(to_string(Verdict::pass)) == "pass");
  // A failure of a simulation is the same ending in both.
  for (const SimulationFailure f : {SimulationFailure::diverged, SimulationFailure::integrator,
                                    SimulationFailure::transform_infeasible}) {
    CHECK(ending_of(run_class_of(f)) == run_ending_of(f));
    CHECK(ending_of(verdict_of(f)) == run_ending_of(f));
  }
  CHECK(flown_run_classes().size() + 1 == all_run_classes().size());
  CHECK_THROWS_WITH(run_class_from_string("pass"), Catch::Contains("known: ok, diverged"));
}

TEST_CASE("sweep: a case's class comes from its run, its design and its actuators", "[sweep]") {
  const AircraftData aircraft = dc8_default();
  const ScaledModel model = scale(aircraft);
  const TrimPoint trim = trim_level_flight(model, 130.0);
  const auto noe = std::make_shared<const NoeManeuver>(NoeParameters{
      .speed_mps = 130.0, .height_m = 250.0, .duration_s = 120.0, .speed_before_mps = 130.0});
  SweepCase c{std::make_shared<const Plant>(aircraft), nullptr, trim.state, {}, trim.theta};
  c.options.duration_s = 20.0;
  SECTION("naive inversion leaves the saddle unstable: diverged") {
    c.controller = [&] {
      return make_controller("naive_inversion", {.design_model = model, .command = noe},
                             json::object());
    };
    const CaseOutcome o = run_and_classify(c);
    CHECK(o.run_class == RunClass::diverged);
    CHECK_THAT(o.message, Catch::Contains("pitch"));
    CHECK(to_json(o)["failed_at_s"].get<double>() < 5.0);
  }
  SECTION("a design that throws InversionError: inversion_failed, no summary") {
    c.controller = []() -> std::shared_ptr<const Controller> {
      throw InversionError("no bounded solution", InversionFailure::growing);
    };
    const CaseOutcome o = run_and_classify(c);
    CHECK(o.run_class == RunClass::inversion_failed);
    CHECK(!o.summary);
    CHECK(to_json(o)["max_total_error_m"].is_null());
  }
  SECTION("a short NOE whose z_c'' jump asks for more elevator than there is") {
    // 50 m in 20 s: the exact inverse's elevator goes past 25 deg for a moment at the jumps.
    const auto short_noe = std::make_shared<const NoeManeuver>(NoeParameters{
        .speed_mps = 130.0, .height_m = 50.0, .duration_s = 20.0, .speed_before_mps = 130.0});
    c.options.duration_s = 25.0;
    c.controller = [&] {
      return make_controller("feedforward_feedback", {.design_model = model, .command = short_noe},
                             json::object());
    };
    c.plant = std::make_shared<const Plant>(
        aircraft, Actuators{ActuatorMode::limited, dc8_actuator_limits()});
    const CaseOutcome o = run_and_classify(c);
    CHECK(o.run_class == RunClass::actuator_limits_exceeded);
    CHECK_THAT(o.message, Catch::Contains("elevator travel"));
    CHECK(o.summary->tracking.max_total_error_m < 1.0);  // it still flew the manoeuvre
    // The same limits on an ideal plant are only reported: the run is ok but not feasible.
    c.plant = std::make_shared<const Plant>(aircraft,
                                            Actuators{ActuatorMode::ideal, dc8_actuator_limits()});
    const CaseOutcome reported = run_and_classify(c);
    CHECK(reported.run_class == RunClass::ok);
    CHECK(to_json(reported)["feasible"] == false);
  }
}

namespace {

// Every field of two outcomes, the summary's numbers and its actuator report included.
void check_same_outcome(const CaseOutcome& a, const CaseOutcome& b) {
  CHECK(to_json(a) == to_json(b));
  REQUIRE(a.summary.has_value() == b.summary.has_value());
  if (!a.summary) return;
  CHECK(to_json(*a.summary) == to_json(*b.summary));
  CHECK(a.summary->tracking.max_abs_ux == b.summary->tracking.max_abs_ux);
  CHECK(a.summary->tracking.max_abs_um == b.summary->tracking.max_abs_um);
}

}  // namespace

TEST_CASE("sweep: a limited run that no limit touches is the ideal one, bit for bit", "[sweep]") {
  const AircraftData aircraft = dc8_default();
  const ScaledModel model = scale(aircraft);
  const TrimPoint trim = trim_level_flight(model, 130.0);
  const auto ideal = std::make_shared<const Plant>(
      aircraft, Actuators{ActuatorMode::ideal, dc8_actuator_limits()});
  const auto limited = std::make_shared<const Plant>(
      aircraft, Actuators{ActuatorMode::limited, dc8_actuator_limits()});
  SweepCase c{ideal, nullptr, trim.state, {}, trim.theta};
  c.options.duration_s = 25.0;
  SECTION("within the limits: the pair's limited outcome is what flying it gives") {
    const auto noe = std::make_shared<const NoeManeuver>();  // the paper's 250 m in 120 s
    c.controller = [&] {
      return make_controller("feedforward_feedback", {.design_model = model, .command = noe},
                             json::object());
    };
    c.options.duration_s = 125.0;
    const auto [on_ideal, on_limited] = run_ideal_and_limited(c, limited);
    REQUIRE(on_ideal.summary->within_limits.has_value());
    REQUIRE(*on_ideal.summary->within_limits);
    check_same_outcome(on_ideal, run_and_classify(c));
    SweepCase flown = c;
    flown.plant = limited;
    check_same_outcome(on_limited, run_and_classify(flown));
    CHECK(on_limited.run_class == RunClass::ok);
  }
  SECTION("beyond them: the limited run is flown, and differs") {
    // 50 m in 20 s: the elevator goes past its travel at the jumps of z_c''.
    const auto noe = std::make_shared<const NoeManeuver>(NoeParameters{
        .speed_mps = 130.0, .height_m = 50.0, .duration_s = 20.0, .speed_before_mps = 130.0});
    c.controller = [&] {
      return make_controller("feedforward_feedback", {.design_model = model, .command = noe},
                             json::object());
    };
    const auto [on_ideal, on_limited] = run_ideal_and_limited(c, limited);
    REQUIRE(on_ideal.summary->within_limits == false);
    CHECK(on_ideal.run_class == RunClass::ok);
    CHECK(on_limited.run_class == RunClass::actuator_limits_exceeded);
    SweepCase flown = c;
    flown.plant = limited;
    check_same_outcome(on_limited, run_and_classify(flown));
    CHECK(on_limited.summary->tracking.max_total_error_m !=
          on_ideal.summary->tracking.max_total_error_m);
  }
  SECTION("a design that fails fails on both") {
    c.controller = []() -> std::shared_ptr<const Controller> {
      throw InversionError("no bounded solution", InversionFailure::growing);
    };
    const auto [on_ideal, on_limited] = run_ideal_and_limited(c, limited);
    CHECK(on_ideal.run_class == RunClass::inversion_failed);
    CHECK(on_limited.run_class == RunClass::inversion_failed);
  }
  SECTION("other plants are refused") {
    c.controller = [&] {
      return make_controller(
          "feedback_only",
          {.design_model = model, .command = std::make_shared<const LevelFlight>(130.0)},
          json::object());
    };
    CHECK_THROWS_AS(run_ideal_and_limited(c, ideal), InputError);
    const auto lagging = std::make_shared<const Plant>(
        aircraft, Actuators{ActuatorMode::limited, dc8_actuator_limits(), true});
    CHECK_THROWS_AS(run_ideal_and_limited(c, lagging), InputError);
    ActuatorLimits other = dc8_actuator_limits();
    other.elevator_max_rad *= 0.5;
    const auto narrower =
        std::make_shared<const Plant>(aircraft, Actuators{ActuatorMode::limited, other});
    CHECK_THROWS_AS(run_ideal_and_limited(c, narrower), InputError);
  }
}

TEST_CASE("sweep: case randomness depends on (seed, case index) only", "[sweep]") {
  CaseRandom a(7, 3), b(7, 3), other_index(7, 4), other_seed(8, 3);
  const std::uint64_t first = a.next();
  CHECK(first == b.next());
  CHECK(first != other_index.next());
  CHECK(first != other_seed.next());
  // Normals: mean 0 and variance 1 within what 20,000 draws allow (5 sigma).
  CaseRandom random(1, 0);
  double sum = 0.0, squares = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double z = random.normal();
    sum += z;
    squares += z * z;
  }
  CHECK(std::abs(sum / n) < 5.0 / std::sqrt(n));
  CHECK(std::abs(squares / n - 1.0) < 5.0 * std::sqrt(2.0 / n));
}

TEST_CASE("sweep: shards are I/N with 0 <= I < N; anything else is one line", "[sweep]") {
  CHECK(to_string(parse_shard("0/1")) == "0/1");
  CHECK(parse_shard("3/4").index == 3);
  CHECK(parse_shard("3/4").contains(7));
  CHECK(!parse_shard("3/4").contains(8));
  for (const char* bad : {"3/2", "-1/2", "1/0", "x", "1/", "/2", "1/2/3", "1.5/2", ""}) {
    INFO(bad);
    try {
      parse_shard(bad);
      FAIL("accepted");
    } catch (const InputError& e) {
      const std::string what = e.what();
      CHECK(what.find('\n') == std::string::npos);
      CHECK_THAT(what, Catch::Contains("--shard"));
    }
  }
}

TEST_CASE("sweep: the rows do not depend on the number of threads", "[sweep]") {
  const ToyStudy study(64, 11);
  SweepOptions one, four;
  one.threads = 1;
  four.threads = 4;
  const SweepRows a = run_sweep(study, one);
  const SweepRows b = run_sweep(study, four);
  CHECK(a.workers == 1);
  CHECK(b.workers == 4);
  REQUIRE(a.rows.size() == 64);
  CHECK(dump(a.rows) == dump(b.rows));
  for (std::size_t i = 0; i < a.rows.size(); ++i) CHECK(a.rows[i]["index"] == i);
}

TEST_CASE("sweep: a crashed sweep resumes from its partial file to the same rows", "[sweep]") {
  const auto folder = scratch("resume");
  SweepOptions options;
  options.threads = 1;
  options.partial_file = folder / "partial.jsonl";
  const ToyStudy crashing(40, 5, 17), healthy(40, 5);
  CHECK_THROWS_WITH(run_sweep(crashing, options), "crash");
  // A kill in the middle of a write leaves half a line: it is dropped and run again.
  std::ofstream(options.partial_file, std::ios::app) << R"({"index":17,"u":0.)";
  const SweepRows resumed = run_sweep(healthy, options);
  CHECK(resumed.resumed == 17);
  CHECK(resumed.computed == 23);
  SweepOptions fresh;
  fresh.threads = 3;
  CHECK(dump(resumed.rows) == dump(run_sweep(healthy, fresh).rows));
  // Nothing left to do: a third run reads everything back.
  CHECK(run_sweep(healthy, options).resumed == 40);
}

TEST_CASE("sweep: a partial file of other settings is refused with one line", "[sweep]") {
  const auto folder = scratch("mismatch");
  SweepOptions options;
  options.partial_file = folder / "partial.jsonl";
  run_sweep(ToyStudy(4, 1), options);
  try {
    run_sweep(ToyStudy(4, 2), options);
    FAIL("accepted");
  } catch (const InputError& e) {
    const std::string what = e.what();
    CHECK(what.find('\n') == std::string::npos);
    CHECK_THAT(what, Catch::Contains("other settings"));
  }
  options.shard = Shard{1, 2};  // the shard is part of what a partial file is for
  CHECK_THROWS_AS(run_sweep(ToyStudy(4, 1), options), InputError);
}

TEST_CASE("sweep: shards merged give the unsharded files byte for byte", "[sweep]") {
  const auto folder = scratch("merge");
  const ToyStudy study(23, 3);
  write_sweep_results(study, Shard{}, run_sweep(study).rows, folder / "whole");
  std::vector<std::filesystem::path> shards;
  for (std::size_t i = 0; i < 3; ++i) {
    SweepOptions options;
    options.shard = Shard{i, 3};
    const SweepRows rows = run_sweep(study, options);
    CHECK(rows.rows.size() == (23 + 2 - i) / 3);
    shards.push_back(folder / fmt::format("shard{}", i));
    write_sweep_results(study, options.shard, rows.rows, shards.back());
  }
  const StudyFactory factory = [](const std::string& name, const json& settings) {
    CHECK(name == "toy");
    return std::make_unique<ToyStudy>(settings["cases"].get<std::size_t>(),
                                      settings["seed"].get<std::uint64_t>());
  };
  merge_sweep_folders({shards[2], shards[0], shards[1]}, folder / "merged", factory);
  for (const char* file : {"rows.jsonl", "toy.csv", "metrics.json"}) {
    INFO(file);
    CHECK(comparable(folder / "whole" / file) == comparable(folder / "merged" / file));
  }
  // The merged block keeps the shards' blocks, in shard order.
  const json merged = json::parse(contents(folder / "merged" / "metrics.json"));
  REQUIRE(merged[ctol::kProvenanceKey]["shards"].size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(merged[ctol::kProvenanceKey]["shards"][i] ==
          json::parse(contents(shards[i] / "metrics.json"))[ctol::kProvenanceKey]);
  }
  CHECK_THROWS_WITH(merge_sweep_folders({shards[0], shards[1]}, folder / "bad", factory),
                    Catch::Contains("2 of 3 shards"));
  // A shard given twice is named as a repeat, before the count of shards is looked at.
  CHECK_THROWS_WITH(
      merge_sweep_folders({shards[0], shards[0], shards[1]}, folder / "bad", factory),
      Catch::Contains(fmt::format("'{}' is shard 0/3, as is '{}': a shard given twice",
                                  shards[0].string(), shards[0].string())));
  std::filesystem::copy(shards[1], folder / "copy1", std::filesystem::copy_options::recursive);
  CHECK_THROWS_WITH(
      merge_sweep_folders({shards[1], shards[0], folder / "copy1"}, folder / "bad", factory),
      Catch::Contains(fmt::format("'{}' is shard 1/3, as is '{}': a shard given twice",
                                  (folder / "copy1").string(), shards[1].string())));
  // A shard of another split of the same study does not fit.
  SweepOptions halves;
  halves.shard = Shard{0, 2};
  write_sweep_results(study, halves.shard, run_sweep(study, halves).rows, folder / "half0");
  CHECK_THROWS_WITH(merge_sweep_folders({shards[0], folder / "half0"}, folder / "bad", factory),
                    Catch::Contains("is shard 0/2, which does not fit shards of 3"));
  CHECK(!std::filesystem::exists(folder / "bad"));
}

TEST_CASE("perturbation: factors multiply the eight coefficients, the file reads back",
          "[perturbation]") {
  const AircraftData nominal = dc8_default();
  AerodynamicFactors factors{};
  for (std::size_t i = 0; i < factors.size(); ++i) factors[i] = 1.0 + 0.01 * (i + 1);
  const AircraftData p = perturb(nominal, factors, "test");
  CHECK(p.CL_alpha.value == nominal.CL_alpha.value * 1.01);
  CHECK(p.Cm_delta_e.value == nominal.Cm_delta_e.value * 1.08);
  CHECK(p.mass_kg.value == nominal.mass_kg.value);  // not a perturbed coefficient
  CHECK(p.Cm_alpha.value < 0.0);
  CHECK_THAT(p.CL0.source, Catch::StartsWith("x1.02 (test) of: "));
  const auto file = scratch("aircraft") / "perturbed.json";
  std::ofstream(file) << to_json(p).dump(2);
  const AircraftData back = read_aircraft_file(file);
  CHECK(to_json(back) == to_json(p));
  // Unit factors and sigma 0 change nothing; a factor <= 0 is refused.
  const AerodynamicFactors ones = lognormal_factors(0.0, {1, 2, 3, 4, 5, 6, 7, 8});
  for (const double f : ones) CHECK(f == 1.0);
  CHECK(to_json(scale(perturb(nominal, ones, "nominal"))) == to_json(scale(nominal)));
  factors[3] = -1.0;
  CHECK_THROWS_AS(perturb(nominal, factors, "bad"), InputError);
}

TEST_CASE("robustness: case 0 is the paper's Fig 6 run; percentiles count failures",
          "[robustness]") {
  RobustnessSettings settings = robustness_smoke_settings();
  settings.limited = false;
  const RobustnessStudy study(settings);
  CHECK(study.case_count() == 1 + 3 * 2);
  const json nominal = study.compute_row(0);
  // fig6: the printed initial state (level trim) gives 0.0282726 m (docs/results.md).
  CHECK(nominal["runs"]["feedforward_feedback_ideal"]["max_total_error_m"].get<double>() ==
        Approx(0.0282726).epsilon(1e-5));
  CHECK(nominal["factors"]["CL0"] == 1.0);
  // Cases 1 + s * samples + k: 1, 2 at 5 %, 3, 4 at 10 %, 5, 6 at 20 %.
  const json sample = study.compute_row(4);
  CHECK(sample["sigma"] == 0.10);
  CHECK(sample["sample"] == 1);
  CHECK(study.compute_row(5)["sigma"] == 0.20);
  CHECK(sample.dump() == study.compute_row(4).dump());
  CHECK(sample["factors"]["CL0"] != 1.0);
  CHECK(to_json(study.aircraft_of(4))["CL0"]["value"] ==
        dc8_default().CL0.value * sample["factors"]["CL0"].get<double>());

  const double inf = std::numeric_limits<double>::infinity();
  CHECK(percentile({3, 1, 2}, 0.5) == 2.0);
  CHECK(percentile({1, 2, 3, 4}, 0.5) == 2.5);
  CHECK(percentile({1, 2, 3, 4}, 0.99) == Approx(3.97));
  CHECK(percentile({1, 2, 3, inf}, 0.5) == 2.5);
  CHECK(std::isinf(percentile({1, 2, 3, inf}, 0.9)));
  CHECK(std::isnan(percentile({}, 0.5)));
}

TEST_CASE("envelope: the grid of heights and durations", "[envelope]") {
  CHECK(parse_grid("24x24") == std::pair<std::size_t, std::size_t>(24, 24));
  CHECK(parse_grid("6x5") == std::pair<std::size_t, std::size_t>(6, 5));
  for (const char* bad : {"6", "6x", "x5", "0x5", "6x-1", "6x5x2", "ax5"}) {
    CHECK_THROWS_AS(parse_grid(bad), InputError);
  }
  const EnvelopeSettings s;
  CHECK(envelope_height_m(s, 0) == 50.0);
  CHECK(envelope_height_m(s, 23) == 4000.0);
  CHECK(envelope_duration_s(s, 23) == 240.0);
  // Log-spaced: the same ratio between neighbours.
  CHECK(envelope_height_m(s, 2) / envelope_height_m(s, 1) ==
        Approx(envelope_height_m(s, 1) / envelope_height_m(s, 0)));
  // Settings survive JSON bit for bit: a merge rebuilds the study from them.
  const EnvelopeStudy study(s);
  CHECK(EnvelopeStudy(envelope_settings_from_json(study.settings())).settings() ==
        study.settings());
}

// The integrator is part of a study's settings: chosen by name, kept through JSON (a merge
// rebuilds the study from it), and the cells agree with the default's to its accuracy.
TEST_CASE("envelope and robustness: the integrator by name", "[envelope][robustness]") {
  EnvelopeSettings s;
  s.heights = s.durations = 1;
  s.height_min_m = s.height_max_m = 100.0;
  s.duration_min_s = s.duration_max_s = 60.0;
  CHECK(s.integrator == "cvode_adams");
  CHECK(RobustnessSettings{}.integrator == fastest_equal_accuracy);
  const json adams = EnvelopeStudy(s).compute_row(0);
  s.integrator = std::string(fastest_equal_accuracy);
  const json per_run = EnvelopeStudy(s).compute_row(0);
  for (const std::string& run : envelope_runs()) {
    INFO(run);
    REQUIRE(per_run["runs"][run]["class"] == adams["runs"][run]["class"]);
    if (adams["runs"][run]["class"] != "ok") continue;
    const double a = adams["runs"][run]["max_total_error_m"].get<double>();
    const double b = per_run["runs"][run]["max_total_error_m"].get<double>();
    if (run.starts_with("feedforward")) {
      CHECK(b == a);  // cvode_adams at its default tolerances, the figures' setting
    } else {
      CHECK(b != a);  // verner7
      CHECK(b == Approx(a).epsilon(1e-8));
    }
  }
  CHECK(study_integrator(std::string(fastest_equal_accuracy), false).method == OdeMethod::verner7);
  CHECK(study_integrator(std::string(fastest_equal_accuracy), true).method == OdeMethod::adams);
  s.integrator = "dop853";
  const EnvelopeStudy study(s);
  CHECK(study.settings()["integrator"] == "dop853");
  CHECK(envelope_settings_from_json(study.settings()).integrator == "dop853");
  const json dop853 = study.compute_row(0);
  for (const std::string& run : envelope_runs()) {
    INFO(run);
    REQUIRE(dop853["runs"][run]["class"] == adams["runs"][run]["class"]);
    if (adams["runs"][run]["class"] != "ok") continue;
    CHECK(dop853["runs"][run]["max_total_error_m"].get<double>() ==
          Approx(adams["runs"][run]["max_total_error_m"].get<double>()).epsilon(1e-6));
  }
  s.integrator = "no_such_integrator";
  CHECK_THROWS_AS(EnvelopeStudy(s), InputError);
  RobustnessSettings r = robustness_smoke_settings();
  r.integrator = "cvode_bdf";
  CHECK(robustness_settings_from_json(RobustnessStudy(r).settings()).integrator == "cvode_bdf");
  r.integrator = "no_such_integrator";
  CHECK_THROWS_AS(RobustnessStudy(r), InputError);
}

TEST_CASE("envelope: known cells have known classes", "[envelope]") {
  const auto cell = [](double height, double duration) {
    EnvelopeSettings s;
    s.heights = s.durations = 1;
    s.height_min_m = s.height_max_m = height;
    s.duration_min_s = s.duration_max_s = duration;
    return EnvelopeStudy(s).compute_row(0);
  };
  SECTION("a tiny, slow NOE: every method is ok, the feedforward far better") {
    const json row = cell(50.0, 240.0);
    CHECK(row["picard"]["class"] == "ok");
    CHECK(row["picard"]["contraction_max"].get<double>() < 0.1);
    CHECK(row["collocation"]["class"] == "not_run");
    for (const std::string& run : envelope_runs()) {
      INFO(run);
      CHECK(row["runs"][run]["class"] == "ok");
    }
    CHECK(row["runs"]["feedforward_feedback_ideal"]["max_total_error_m"].get<double>() * 100.0 <
          row["runs"]["feedback_only_ideal"]["max_total_error_m"].get<double>());
  }
  SECTION("too aggressive (4000 m in 8 s): the inversion fails, so does the feedforward") {
    const json row = cell(4000.0, 8.0);
    CHECK(row["picard"]["class"] == "inversion_failed");
    CHECK(row["collocation"]["class"] == "inversion_failed");
    CHECK(row["runs"]["feedforward_feedback_ideal"]["class"] == "inversion_failed");
    CHECK(row["runs"]["feedforward_feedback_limited"]["class"] == "inversion_failed");
    CHECK(row["runs"]["feedback_only_ideal"]["class"] != "ok");
  }
  SECTION("280 m in 8 s: Picard runs out of iterations still contracting; collocation converges") {
    const json row = cell(280.0, 8.0);
    CHECK(row["picard"]["class"] == "inversion_failed");
    CHECK(row["picard"]["failure"] == "max_iterations");
    CHECK(row["picard"]["iterations"] == 60);
    CHECK(row["picard"]["contraction_last"].get<double>() < 1.0);
    CHECK(row["picard"]["contraction_last"].get<double>() > 0.5);
    CHECK(row["collocation"]["class"] == "ok");
  }
}
