#include "nlopt_search.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"

namespace ctol::detail {
namespace {

// What NLopt sees for a robustness that is not finite (+infinity: a NaN or an unbounded margin).
// BOBYQA builds quadratic models from differences and squares of the values it sees, which are
// NaN for an infinite value: this is the largest magnitude whose square is still finite.
const double kNonFiniteStandIn = std::sqrt(std::numeric_limits<double>::max());

std::string algorithm_name(nlopt_algorithm algorithm) {
  const char* name = nlopt_algorithm_to_string(algorithm);
  return std::string("NLopt ") + (name != nullptr ? name : "algorithm");
}

std::string result_name(nlopt_result result) {
  const char* name = nlopt_result_to_string(result);
  return name != nullptr ? std::string("NLOPT_") + name : fmt::format("code {}", int(result));
}

// `call` on `opt` returned the failure `result`: NLopt's own message, when it gives one, follows.
Error nlopt_failure(nlopt_opt opt, const char* call, nlopt_result result) {
  const char* message = nlopt_get_errmsg(opt);
  const bool has_message = message != nullptr && *message != '\0';
  return Error(fmt::format("{}: {} returned {}{}", algorithm_name(nlopt_get_algorithm(opt)), call,
                           result_name(result), has_message ? fmt::format(" ({})", message) : ""));
}

// One nlopt_opt, destroyed with its holder.
class NloptHolder {
 public:
  NloptHolder(nlopt_algorithm algorithm, unsigned dimension)
      : opt_(nlopt_create(algorithm, dimension)) {
    if (opt_ == nullptr) {
      throw Error(fmt::format("{}: nlopt_create failed for {} coordinates",
                              algorithm_name(algorithm), dimension));
    }
  }
  ~NloptHolder() { nlopt_destroy(opt_); }
  NloptHolder(const NloptHolder&) = delete;
  NloptHolder& operator=(const NloptHolder&) = delete;
  nlopt_opt get() const { return opt_; }

 private:
  nlopt_opt opt_;
};

struct ObjectiveContext {
  SearchSession* session = nullptr;
  nlopt_opt opt = nullptr;
  // An exception must not unwind through NLopt's C frames: kept here and rethrown after it returns.
  std::exception_ptr error;
};

double session_objective(unsigned n, const double* x, double* /*gradient*/, void* data) {
  auto& context = *static_cast<ObjectiveContext*>(data);
  // Some algorithms (CRS2's initial population) call on after a forced stop: nothing is flown.
  if (context.error || context.session->done()) {
    nlopt_force_stop(context.opt);
    return kNonFiniteStandIn;
  }
  double r = kNonFiniteStandIn;
  try {
    r = context.session->simulate_unit(std::vector<double>(x, x + n));
  } catch (...) {
    context.error = std::current_exception();
  }
  if (context.error || context.session->done()) nlopt_force_stop(context.opt);
  return std::isfinite(r) ? r : std::copysign(kNonFiniteStandIn, r);
}

// One start of `algorithm` from `start`, limited to what the session has left.
nlopt_result run_start(SearchSession& session, nlopt_algorithm algorithm, std::vector<double> start,
                       const NloptConfigure& configure) {
  const auto n = static_cast<unsigned>(session.dimension());
  NloptHolder holder(algorithm, n);
  nlopt_opt opt = holder.get();
  ObjectiveContext context{&session, opt, nullptr};
  const std::size_t left = session.budget() - session.samples().size();
  check_nlopt_setting(nlopt_set_lower_bounds1(opt, 0.0), opt, "nlopt_set_lower_bounds1");
  check_nlopt_setting(nlopt_set_upper_bounds1(opt, 1.0), opt, "nlopt_set_upper_bounds1");
  check_nlopt_setting(nlopt_set_min_objective(opt, session_objective, &context), opt,
                      "nlopt_set_min_objective");
  // NLopt's limit is an int; a start that reaches it is followed by another.
  check_nlopt_setting(nlopt_set_maxeval(opt, int(std::min<std::size_t>(left, INT_MAX))), opt,
                      "nlopt_set_maxeval");
  configure(opt, start);
  double minimum = 0.0;
  const nlopt_result result = nlopt_optimize(opt, start.data(), &minimum);
  if (context.error) std::rethrow_exception(context.error);
  if (result < 0 && result != NLOPT_FORCED_STOP && result != NLOPT_ROUNDOFF_LIMITED) {
    throw nlopt_failure(opt, "nlopt_optimize", result);
  }
  return result;
}

}  // namespace

void check_nlopt_setting(nlopt_result result, nlopt_opt opt, const char* call) {
  if (result != NLOPT_SUCCESS) throw nlopt_failure(opt, call, result);
}

void nlopt_search(SearchSession& session, nlopt_algorithm algorithm, std::uint64_t seed,
                  const NloptConfigure& configure) {
  CaseRandom starts(seed, 1);
  while (!session.done()) {
    std::vector<double> start = uniform_unit_point(starts, session.dimension());
    // NLopt's generator is per thread (Debian builds it so): seeded here, a start draws the same
    // numbers whatever ran on this thread before.
    nlopt_srand(static_cast<unsigned long>(starts.next()));
    const std::size_t before = session.samples().size();
    const nlopt_result result = run_start(session, algorithm, std::move(start), configure);
    // A converged or roundoff-limited start is followed by another; one that flew nothing would
    // repeat for ever.
    if (!session.done() && session.samples().size() == before) {
      throw Error(fmt::format("{}: returned {} without a simulation", algorithm_name(algorithm),
                              result_name(result)));
    }
  }
}

}  // namespace ctol::detail
