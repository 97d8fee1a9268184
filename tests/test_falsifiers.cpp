// The falsifiers on synthetic robustness functions (no aircraft): the search session's checks,
// and for every registered falsifier determinism, the budget, the stop at the first negative
// robustness, the box, the same samples beside another thread, and that the optimisers find a
// small violating region far more often than random sampling does.
#include <algorithm>
#include <bit>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "../core/src/falsification/nlopt_search.hpp"
#include "ctol/falsification/falsifier.hpp"

using namespace ctol;
using nlohmann::json;

namespace {

const std::vector<std::string> kFalsifiers = {"random", "crs2_lm", "bobyqa_restarts"};

std::vector<std::string> registered_falsifiers() {
  return FalsifierRegistry::instance().names();
}

// Positive on every box below whose first lower bound is >= -2.
double positive_everywhere(const std::vector<double>& x) {
  return 3.0 + x[0];
}

// Negative on the part of [0, 1]^n where x0 > 0.7.
double negative_past_07(const std::vector<double>& x) {
  return 0.7 - x[0];
}

// A smooth bowl of [0, 1]^2 whose negative region is a small tilted ellipse around
// (0.71, 0.23) of area 9.1e-4: uniform sampling finds it with probability 0.17 in 200 samples.
double small_basin(const std::vector<double>& x) {
  const double d0 = x[0] - 0.71, d1 = x[1] - 0.23;
  return d0 * d0 + 4.0 * d1 * d1 + 2.0 * d0 * d1 - 0.0005;
}

std::vector<FalsificationSample> run(const std::string& name, std::uint64_t seed,
                                     SearchSession::Robustness robustness, std::size_t budget = 200,
                                     std::size_t dimension = 2) {
  SearchSession session(std::vector<double>(dimension, 0.0), std::vector<double>(dimension, 1.0),
                        budget, std::move(robustness));
  run_falsifier(name, session, seed);
  return session.samples();
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// The same inputs and robustness values, bit for bit.
bool same_samples(const std::vector<FalsificationSample>& a,
                  const std::vector<FalsificationSample>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].input.size() != b[k].input.size()) return false;
    if (!same_bits(a[k].robustness, b[k].robustness)) return false;
    for (std::size_t i = 0; i < a[k].input.size(); ++i) {
      if (!same_bits(a[k].input[i], b[k].input[i])) return false;
    }
  }
  return true;
}

}  // namespace

TEST_CASE("The falsifiers are registered baseline first", "[falsification]") {
  const std::vector<std::string> names = registered_falsifiers();
  REQUIRE(!names.empty());
  CHECK(names.front() == "random");
  std::vector<std::size_t> positions;
  for (const std::string& name : kFalsifiers) {
    const auto it = std::find(names.begin(), names.end(), name);
    REQUIRE(it != names.end());
    positions.push_back(std::size_t(it - names.begin()));
  }
  CHECK(std::is_sorted(positions.begin(), positions.end()));
  SearchSession session({0.0}, {1.0}, 1, negative_past_07);
  CHECK_THROWS_AS(run_falsifier("no_such_falsifier", session, 1), InputError);
  CHECK(session.samples().empty());
}

TEST_CASE("A search session refuses a bad box, budget or robustness", "[falsification]") {
  const auto make = [](std::vector<double> lower, std::vector<double> upper, std::size_t budget,
                       SearchSession::Robustness r) {
    SearchSession session(std::move(lower), std::move(upper), budget, std::move(r));
  };
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_NOTHROW(make({0.0, 1.0}, {0.0, 2.0}, 1, negative_past_07));
  CHECK_THROWS_AS(make({0.0, 0.0}, {1.0}, 10, negative_past_07), InputError);
  CHECK_THROWS_AS(make({}, {}, 10, negative_past_07), InputError);
  CHECK_THROWS_AS(make({0.0, 2.0}, {1.0, 1.0}, 10, negative_past_07), InputError);
  CHECK_THROWS_AS(make({0.0, nan}, {1.0, 1.0}, 10, negative_past_07), InputError);
  CHECK_THROWS_AS(make({0.0, 0.0}, {1.0, inf}, 10, negative_past_07), InputError);
  CHECK_THROWS_AS(make({-inf}, {1.0}, 10, negative_past_07), InputError);
  CHECK_THROWS_AS(make({0.0}, {1.0}, 0, negative_past_07), InputError);
  CHECK_THROWS_AS(make({0.0}, {1.0}, 10, SearchSession::Robustness{}), InputError);

  SearchSession session({0.0, 0.0}, {1.0, 1.0}, 10, negative_past_07);
  CHECK_THROWS_AS(session.simulate({0.5}), InputError);
  CHECK_THROWS_AS(session.simulate({0.5, nan}), InputError);
  CHECK_THROWS_AS(session.simulate_unit({0.5, 0.5, 0.5}), InputError);
  CHECK_THROWS_AS(session.best(), Error);
  CHECK(session.samples().empty());
}

TEST_CASE("A search session clamps, records and stops", "[falsification]") {
  int calls = 0;
  const auto counted = [&](const std::vector<double>& x) {
    ++calls;
    return x[0] < 0.0 ? std::numeric_limits<double>::quiet_NaN() : 1.0 - x[0] - x[1];
  };
  SearchSession session({-1.0, 0.0}, {1.0, 0.5}, 4, counted);
  CHECK(session.from_unit({0.25, 0.5}) == std::vector<double>{-0.5, 0.25});
  // Outside the box: clamped before it is flown.
  CHECK(session.simulate({-3.0, 7.0}) == std::numeric_limits<double>::infinity());
  CHECK(session.samples()[0].input == std::vector<double>{-1.0, 0.5});
  // A NaN robustness is recorded as +infinity and falsifies nothing.
  CHECK(session.samples()[0].robustness == std::numeric_limits<double>::infinity());
  CHECK(session.simulate_unit({0.75, 0.0}) == 0.5);
  CHECK(session.samples()[1].input == std::vector<double>{0.5, 0.0});
  CHECK(session.simulate({0.5, 0.0}) == 0.5);
  CHECK(&session.best() == &session.samples()[1]);  // the first of equal values
  CHECK_FALSE(session.done());
  CHECK(session.simulate({1.0, 0.5}) == -0.5);
  CHECK(session.falsified());
  CHECK(session.done());
  CHECK(&session.best() == &session.samples()[3]);
  // After done(): +infinity, nothing flown or recorded.
  CHECK(session.simulate({0.0, 0.0}) == std::numeric_limits<double>::infinity());
  CHECK(session.simulate_unit({0.0, 0.0}) == std::numeric_limits<double>::infinity());
  CHECK(calls == 4);
  CHECK(session.samples().size() == 4);

  SearchSession spent({0.0}, {1.0}, 2, positive_everywhere);
  spent.simulate({0.1});
  spent.simulate({0.2});
  CHECK(spent.done());
  CHECK_FALSE(spent.falsified());
  CHECK(spent.simulate({0.3}) == std::numeric_limits<double>::infinity());
  CHECK(spent.samples().size() == 2);
}

TEST_CASE("Every falsifier gives the same samples from the same seed", "[falsification]") {
  for (const std::string& name : registered_falsifiers()) {
    INFO("falsifier " << name);
    const auto first = run(name, 7, positive_everywhere, 120, 3);
    const auto again = run(name, 7, positive_everywhere, 120, 3);
    const auto other = run(name, 8, positive_everywhere, 120, 3);
    REQUIRE(first.size() == 120);
    CHECK(same_samples(first, again));
    CHECK_FALSE(same_samples(first, other));
    CHECK(same_samples(run(name, 3, small_basin), run(name, 3, small_basin)));
  }
}

TEST_CASE("Every falsifier spends its whole budget inside the box when nothing is negative",
          "[falsification]") {
  // A box with a flat coordinate: the unit cube still maps onto it.
  const std::vector<double> lower = {-2.0, 10.0, 5.0}, upper = {3.0, 10.5, 5.0};
  for (const std::string& name : registered_falsifiers()) {
    for (std::size_t dimension = 1; dimension <= 3; ++dimension) {
      for (std::size_t budget : {1, 2, 7, 150}) {
        INFO("falsifier " << name << ", dimension " << dimension << ", budget " << budget);
        SearchSession session(std::vector<double>(lower.begin(), lower.begin() + dimension),
                              std::vector<double>(upper.begin(), upper.begin() + dimension), budget,
                              positive_everywhere);
        run_falsifier(name, session, 11);
        REQUIRE(session.samples().size() == budget);
        CHECK_FALSE(session.falsified());
        for (const FalsificationSample& s : session.samples()) {
          REQUIRE(s.input.size() == dimension);
          for (std::size_t i = 0; i < dimension; ++i) {
            CHECK(s.input[i] >= lower[i]);
            CHECK(s.input[i] <= upper[i]);
          }
        }
      }
    }
  }
}

TEST_CASE("Every falsifier stops at the first negative robustness", "[falsification]") {
  for (const std::string& name : registered_falsifiers()) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      for (std::size_t dimension : {1, 3}) {
        INFO("falsifier " << name << ", seed " << seed << ", dimension " << dimension);
        const auto samples = run(name, seed, negative_past_07, 200, dimension);
        REQUIRE(!samples.empty());
        CHECK(samples.size() < 200);
        CHECK(samples.back().robustness < 0.0);
        const auto negatives =
            std::count_if(samples.begin(), samples.end(),
                          [](const FalsificationSample& s) { return s.robustness < 0.0; });
        CHECK(negatives == 1);
      }
    }
  }
}

TEST_CASE("Every falsifier searches on where the robustness is NaN", "[falsification]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto nan_then_positive = [&](const std::vector<double>& x) {
    return x[0] < 0.5 ? nan : 1.0 + x[0];
  };
  const auto nan_then_negative = [&](const std::vector<double>& x) {
    return x[0] < 0.3 ? nan : 0.8 - x[0];
  };
  for (const std::string& name : registered_falsifiers()) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      INFO("falsifier " << name << ", seed " << seed);
      const auto spent = run(name, seed, nan_then_positive, 150, 2);
      CHECK(spent.size() == 150);
      CHECK(std::none_of(spent.begin(), spent.end(), [](const FalsificationSample& s) {
        return std::isnan(s.robustness) || s.robustness < 0.0;
      }));
      CHECK(std::any_of(spent.begin(), spent.end(),
                        [](const FalsificationSample& s) { return std::isinf(s.robustness); }));
      const auto found = run(name, seed, nan_then_negative, 150, 2);
      CHECK(found.back().robustness < 0.0);
    }
  }
}

TEST_CASE("What the robustness throws reaches the caller of every falsifier", "[falsification]") {
  for (const std::string& name : registered_falsifiers()) {
    INFO("falsifier " << name);
    int calls = 0;
    SearchSession session({0.0, 0.0}, {1.0, 1.0}, 100, [&](const std::vector<double>& x) {
      if (++calls == 5) throw std::domain_error("robustness undefined");
      return positive_everywhere(x);
    });
    CHECK_THROWS_AS(run_falsifier(name, session, 2), std::domain_error);
    CHECK(calls == 5);
    CHECK(session.samples().size() == 4);
  }
}

TEST_CASE("The optimisers find a small violating region far more often than random sampling",
          "[falsification]") {
  // Measured over seeds 1 to 10, budget 200: random 1, crs2_lm 10, bobyqa_restarts 10; over
  // seeds 1 to 1000: 169, 990 and 1000.
  std::vector<int> falsified;
  for (const std::string& name : kFalsifiers) {
    int count = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const auto samples = run(name, seed, small_basin, 200, 2);
      count += samples.back().robustness < 0.0 ? 1 : 0;
    }
    falsified.push_back(count);
  }
  INFO("falsified of 10: random " << falsified[0] << ", crs2_lm " << falsified[1]
                                  << ", bobyqa_restarts " << falsified[2]);
  CHECK(falsified[0] <= 4);
  CHECK(falsified[1] >= 8);
  CHECK(falsified[2] >= 8);
}

namespace {

// Makes two threads take their robustness evaluations in turn, so that whatever each draws
// between two evaluations is interleaved with the other's draws.
class Lockstep {
 public:
  void step(int me) {
    std::unique_lock lock(mutex_);
    ++calls_[me];
    changed_.notify_all();
    changed_.wait(lock, [&] { return finished_[1 - me] || calls_[1 - me] >= calls_[me]; });
  }
  void finish(int me) {
    const std::lock_guard lock(mutex_);
    finished_[me] = true;
    changed_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  long calls_[2] = {0, 0};
  bool finished_[2] = {false, false};
};

}  // namespace

TEST_CASE("A falsifier beside another thread gives the samples it gives alone", "[falsification]") {
  for (const std::string& name : registered_falsifiers()) {
    INFO("falsifier " << name);
    const std::uint64_t seeds[2] = {21, 22};
    const std::vector<FalsificationSample> alone[2] = {run(name, seeds[0], positive_everywhere),
                                                       run(name, seeds[1], positive_everywhere)};
    Lockstep lockstep;
    std::vector<FalsificationSample> beside[2];
    std::exception_ptr errors[2];
    const auto work = [&](int me) {
      try {
        beside[me] = run(name, seeds[me], [&](const std::vector<double>& x) {
          lockstep.step(me);
          return positive_everywhere(x);
        });
      } catch (...) {
        errors[me] = std::current_exception();
      }
      lockstep.finish(me);
    };
    std::thread first(work, 0), second(work, 1);
    first.join();
    second.join();
    for (int k = 0; k < 2; ++k) {
      if (errors[k]) std::rethrow_exception(errors[k]);
      CHECK(same_samples(alone[k], beside[k]));
    }
    CHECK_FALSE(same_samples(alone[0], alone[1]));
  }
}

TEST_CASE("The falsifiers' parameters are checked", "[falsification]") {
  const auto search = [](const std::string& name, const json& given, std::size_t dimension) {
    const FalsifierType& entry = FalsifierRegistry::instance().find(name);
    SearchSession session(std::vector<double>(dimension, 0.0), std::vector<double>(dimension, 1.0),
                          60, positive_everywhere);
    entry.search(session, checked_parameters(given, entry.parameters, "parameters"), 5);
    return session.samples().size();
  };
  CHECK(search("crs2_lm", {{"population", 3}}, 2) == 60);
  CHECK(search("crs2_lm", {{"population", 0}}, 2) == 60);
  CHECK_THROWS_AS(search("crs2_lm", {{"population", 2}}, 2), InputError);
  CHECK_THROWS_AS(search("crs2_lm", {{"population", 4.5}}, 2), InputError);
  CHECK_THROWS_AS(search("crs2_lm", {{"population", -1}}, 2), ParameterError);
  for (std::size_t dimension = 1; dimension <= 3; ++dimension) {
    CHECK(search("bobyqa_restarts", {{"initial_step", 0.5}}, dimension) == 60);
    CHECK(search("bobyqa_restarts", {{"initial_step", 0.01}, {"xtol_rel", 0.5}}, dimension) == 60);
  }
  CHECK_THROWS_AS(search("bobyqa_restarts", {{"initial_step", 0.6}}, 2), ParameterError);
  CHECK_THROWS_AS(search("bobyqa_restarts", {{"initial_step", 0.0}}, 2), ParameterError);
  CHECK_THROWS_AS(search("bobyqa_restarts", {{"xtol_rel", 0.0}}, 2), ParameterError);
  CHECK_THROWS_AS(search("random", {{"population", 3}}, 2), ParameterError);
}

TEST_CASE("An NLopt failure is an error naming the algorithm and the code", "[falsification]") {
  SearchSession session({0.0, 0.0}, {1.0, 1.0}, 50, positive_everywhere);
  // BOBYQA refuses an initial step above half the box.
  const auto too_wide = [](nlopt_opt opt, const std::vector<double>&) {
    nlopt_set_initial_step1(opt, 0.75);
  };
  try {
    detail::nlopt_search(session, NLOPT_LN_BOBYQA, 1, too_wide);
    FAIL("no error");
  } catch (const InputError&) {
    FAIL("an NLopt failure is not bad input");
  } catch (const Error& e) {
    CHECK_THAT(std::string(e.what()),
               Catch::Contains("LN_BOBYQA") && Catch::Contains("NLOPT_INVALID_ARGS"));
  }
  CHECK(session.samples().empty());
}
