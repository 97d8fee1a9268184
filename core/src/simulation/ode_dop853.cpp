// The DOP853 driver of integrate_ode: the explicit Runge-Kutta method of Dormand and Prince of
// order 8 with error estimators of orders 5 and 3 and a 7th-order dense output (Hairer, Norsett,
// Wanner, Solving Ordinary Differential Equations I, 2nd ed., Sec. II.10; the coefficients and
// the step control of Hairer's dop853.f). On fixed-size Eigen vectors for the suite's 6-state
// closed loop: no function pointers per vector operation, unlike SUNDIALS' N_Vector.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "ode_integrator_internal.hpp"

namespace ctol::ode_internal {
namespace {

// The coefficients as exact doubles (shortest round-trip form of Hairer's 30-digit values).
namespace dop853 {
// nodes c_i
inline constexpr double c[16] = {0.0,
                                 0.05260015195876773,
                                 0.0789002279381516,
                                 0.1183503419072274,
                                 0.2816496580927726,
                                 0.3333333333333333,
                                 0.25,
                                 0.3076923076923077,
                                 0.6512820512820513,
                                 0.6,
                                 0.8571428571428571,
                                 1.0,
                                 1.0,
                                 0.1,
                                 0.2,
                                 0.7777777777777778};
// a_ij, row 12 = the weights b of the 8th-order solution; rows 13-15: dense-output stages
inline constexpr double a[16][16] = {
    {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
     0.0},
    {0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
     0.0, 0.0, 0.0},
    {0.02958758547680685, 0.0, 0.08876275643042054, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
     0.0, 0.0, 0.0, 0.0},
    {0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
     0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242, 0.0, 0.0, 0.0, 0.0,
     0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.0, 0.0, 0.0,
     0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402,
     0.008273789163814023, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671,
     20.154067550477894, -43.48988418106996, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193,
     15.279233632882423, -33.28821096898486, -0.020331201708508627, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
     0.0},
    {-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927,
     -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 0.0, 0.0, 0.0,
     0.0, 0.0, 0.0},
    {2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188,
     27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303,
     0.6433927460157636, 0.0, 0.0, 0.0, 0.0, 0.0},
    {0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003,
     -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034,
     0.04471061572777259, 0.0, 0.0, 0.0, 0.0},
    {0.056167502283047954, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25350021021662483, -0.2462390374708025,
     -0.12419142326381637, 0.15329179827876568, 0.00820105229563469, 0.007567897660545699,
     -0.008298, 0.0, 0.0, 0.0},
    {0.03183464816350214, 0.0, 0.0, 0.0, 0.0, 0.028300909672366776, 0.053541988307438566,
     -0.05492374857139099, 0.0, 0.0, -0.00010834732869724932, 0.0003825710908356584,
     -0.00034046500868740456, 0.1413124436746325, 0.0, 0.0},
    {-0.42889630158379194, 0.0, 0.0, 0.0, 0.0, -4.697621415361164, 7.683421196062599,
     4.06898981839711, 0.3567271874552811, 0.0, 0.0, 0.0, -0.0013990241651590145,
     2.9475147891527724, -9.15095847217987, 0.0},
};
// 5th- and 3rd-order error estimators (weights of the 12 stages)
inline constexpr double e5[12] = {0.01312004499419488,
                                  0.0,
                                  0.0,
                                  0.0,
                                  0.0,
                                  -1.2251564463762044,
                                  -0.4957589496572502,
                                  1.6643771824549864,
                                  -0.35032884874997366,
                                  0.3341791187130175,
                                  0.08192320648511571,
                                  -0.022355307863886294};
inline constexpr double e3[12] = {-0.18980075407240762,
                                  0.0,
                                  0.0,
                                  0.0,
                                  0.0,
                                  4.450312892752409,
                                  1.8915178993145003,
                                  -5.801203960010585,
                                  -0.4226823213237919,
                                  -0.1521609496625161,
                                  0.20136540080403034,
                                  0.02265179219836082};
// dense output, coefficients 4-7 of the 7th-order interpolant (stages 1-16)
inline constexpr double d[4][16] = {
    {-8.428938276109013, 0.0, 0.0, 0.0, 0.0, 0.5667149535193777, -3.0689499459498917,
     2.38466765651207, 2.117034582445028, -0.871391583777973, 2.2404374302607883,
     0.6315787787694688, -0.08899033645133331, 18.148505520854727, -9.194632392478356,
     -4.436036387594894},
    {10.427508642579134, 0.0, 0.0, 0.0, 0.0, 242.28349177525817, 165.20045171727028,
     -374.5467547226902, -22.113666853125306, 7.733432668472264, -30.674084731089398,
     -9.332130526430229, 15.697238121770845, -31.139403219565178, -9.35292435884448,
     35.81684148639408},
    {19.985053242002433, 0.0, 0.0, 0.0, 0.0, -387.0373087493518, -189.17813819516758,
     527.8081592054236, -11.57390253995963, 6.8812326946963, -1.0006050966910838,
     0.7777137798053443, -2.778205752353508, -60.19669523126412, 84.32040550667716,
     11.99229113618279},
    {-25.69393346270375, 0.0, 0.0, 0.0, 0.0, -154.18974869023643, -231.5293791760455,
     357.6391179106141, 93.40532418362432, -37.45832313645163, 104.0996495089623, 29.8402934266605,
     -43.53345659001114, 96.32455395918828, -39.17726167561544, -149.72683625798564},
};
inline constexpr int stages = 12;  // evaluations per step (the 13th, f at the new point, is FSAL)
// Step-size control of dop853.f: safety factor, step ratio bounds 1/3 .. 6.
inline constexpr double safety = 0.9, shrink_limit = 1.0 / 3.0, growth_limit = 6.0;
}  // namespace dop853

template <int N>
class Dop853 {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  explicit Dop853(const OdeProblem& problem)
      : p_(problem), options_(*problem.options), n_(static_cast<Eigen::Index>(problem.dimension)) {
    for (Vector& k : k_) k.setZero(n_);
    for (Vector& f : dense_) f.setZero(n_);
    y_ = Eigen::Map<const Vector>(problem.y0.data(), n_);
    y_new_.setZero(n_);
    work_.setZero(n_);
  }

  OdeStatistics run() {
    const double tiny = time_tolerance(p_);
    t_ = p_.t0;
    emit_outputs_up_to(t_, tiny, false);
    const std::vector<double> stops = segment_stops(p_, tiny);
    for (std::size_t segment = 0; segment < stops.size(); ++segment) {
      if (segment > 0) ++statistics_.restarts;
      integrate_segment(stops[segment], tiny);
    }
    return statistics_;
  }

 private:
  // f at (t, y) into dydt, with the checks and the left limit at the segment end, as in the
  // SUNDIALS drivers (ode_sundials.cpp).
  void evaluate(double t, const Vector& y, Vector& dydt) {
    const auto size = static_cast<std::size_t>(n_);
    // allFinite is one vectorised pass; the index is looked for only on failure.
    if (!y.allFinite()) {
      check_finite(std::span<const double>(y.data(), size), true, t, bad_);
      fail("RHS_NONFINITE", "");
    }
    const double t_f = t >= segment_end_ ? before_segment_end_ : t;
    dydt.setConstant(n_, std::numeric_limits<double>::quiet_NaN());  // unwritten entries show
    ++statistics_.rhs_evaluations;
    (*p_.f)(t_f, std::span<const double>(y.data(), size), std::span<double>(dydt.data(), size));
    if (!dydt.allFinite()) {
      check_finite(std::span<const double>(dydt.data(), size), false, t, bad_);
      fail("RHS_NONFINITE", "");
    }
  }

  [[noreturn]] void fail(const char* flag, const std::string& message) const {
    throw_integration_error("DOP853", t_, flag, bad_, message,
                            std::span<const double>(y_.data(), static_cast<std::size_t>(n_)));
  }

  // One segment [t_, stop]: f restarts at t_ (right-continuous), steps end exactly on stop.
  void integrate_segment(double stop, double tiny) {
    segment_end_ = stop;
    before_segment_end_ = std::nextafter(stop, -std::numeric_limits<double>::infinity());
    evaluate(t_, y_, k_[0]);
    double h = initial_step(stop - t_);
    bool rejected = false;
    while (t_ < stop) {
      if (++steps_since_output_ > options_.max_steps_between_outputs)
        fail("TOO_MUCH_WORK", std::to_string(options_.max_steps_between_outputs) +
                                  " steps without reaching the next output time");
      if (!(h > 4.0 * std::numeric_limits<double>::epsilon() * std::abs(t_)))
        fail("STEP_TOO_SMALL", "step size " + format_number(h) + " at the roundoff of t");
      const bool last = t_ + 1.01 * h >= stop;
      if (last) h = stop - t_;
      const double t_new = last ? stop : t_ + h;
      double error = 0.0;
      if (!domain_.within_domain(
              t_, h, [&] { error = attempt_step(h, t_new); }, statistics_)) {
        h = domain_.retry_step();  // a step too long for the domain of f (DomainRetry)
        rejected = true;
        continue;
      }
      if (error <= 1.0) {
        ++statistics_.steps;
        emit_outputs_up_to(t_new, tiny, true, h);
        y_.swap(y_new_);
        k_[0].swap(k_[dop853::stages]);
        t_ = t_new;
        const double ratio =
            error > 0.0 ? dop853::safety * std::pow(error, -1.0 / 8.0) : dop853::growth_limit;
        double next = h * std::clamp(ratio, dop853::shrink_limit, dop853::growth_limit);
        if (rejected) next = std::min(next, h);
        h = limit_step(domain_.next_step(t_, next));
        rejected = false;
      } else {
        ++statistics_.error_test_failures;
        h *= std::max(dop853::shrink_limit, dop853::safety * std::pow(error, -1.0 / 8.0));
        rejected = true;
      }
    }
  }

  // The step's stages and error and, when the error accepts it, f at its end: every evaluation of
  // f that a step too long can take outside the domain of f.
  double attempt_step(double h, double t_new) {
    compute_stages(h);
    const double error = error_norm(h);
    if (error <= 1.0) evaluate(t_new, y_new_, k_[dop853::stages]);
    return error;
  }

  double limit_step(double h) const {
    return options_.max_step > 0.0 ? std::min(h, options_.max_step) : h;
  }

  // The starting step of Hairer's hinit: from |y|, |f| and a difference quotient of f.
  double initial_step(double interval) {
    const double rtol = options_.relative_tolerance, atol = options_.absolute_tolerance;
    const auto rms = [this](const Vector& v) { return std::sqrt(v.squaredNorm() / n_); };
    const Vector scale = (y_.cwiseAbs() * rtol).array() + atol;
    const double d0 = rms(y_.cwiseQuotient(scale)), d1 = rms(k_[0].cwiseQuotient(scale));
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = limit_step(std::min(h0, interval));
    work_ = y_ + h0 * k_[0];
    evaluate(t_ + h0, work_, k_[1]);
    const double d2 = rms((k_[1] - k_[0]).cwiseQuotient(scale)) / h0;
    const double h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? std::max(1e-6, h0 * 1e-3)
                                                   : std::pow(0.01 / std::max(d1, d2), 1.0 / 8.0);
    return limit_step(std::min({100.0 * h0, h1, interval}));
  }

  // Stages 2..12 and the 8th-order solution y_new_ = y_ + h sum b_j k_j.
  void compute_stages(double h) {
    for (int s = 1; s <= dop853::stages; ++s) {
      Vector& target = s < dop853::stages ? work_ : y_new_;
      target = y_;
      for (int j = 0; j < s; ++j) {
        if (dop853::a[s][j] != 0.0) target.noalias() += (h * dop853::a[s][j]) * k_[j];
      }
      if (s < dop853::stages) evaluate(t_ + dop853::c[s] * h, work_, k_[s]);
    }
  }

  // Hairer's combination of the 5th- and 3rd-order estimates, in the weighted RMS norm.
  double error_norm(double h) {
    const double rtol = options_.relative_tolerance, atol = options_.absolute_tolerance;
    const Vector scale = (y_.cwiseAbs().cwiseMax(y_new_.cwiseAbs()) * rtol).array() + atol;
    Vector err5 = Vector::Zero(n_), err3 = Vector::Zero(n_);
    for (int j = 0; j < dop853::stages; ++j) {
      if (dop853::e5[j] != 0.0) err5.noalias() += dop853::e5[j] * k_[j];
      if (dop853::e3[j] != 0.0) err3.noalias() += dop853::e3[j] * k_[j];
    }
    const double e5 = err5.cwiseQuotient(scale).squaredNorm();
    const double e3 = err3.cwiseQuotient(scale).squaredNorm();
    if (e5 == 0.0 && e3 == 0.0) return 0.0;
    return std::abs(h) * e5 / std::sqrt((e5 + 0.01 * e3) * static_cast<double>(n_));
  }

  // The three extra stages and the coefficients of the 7th-order interpolant of the last step.
  void prepare_dense_output(double h) {
    for (int s = dop853::stages + 1; s < 16; ++s) {
      work_ = y_;
      for (int j = 0; j < s; ++j) {
        if (dop853::a[s][j] != 0.0) work_.noalias() += (h * dop853::a[s][j]) * k_[j];
      }
      evaluate(t_ + dop853::c[s] * h, work_, k_[s]);
    }
    dense_[0] = y_new_ - y_;
    dense_[1] = h * k_[0] - dense_[0];
    dense_[2] = 2.0 * dense_[0] - h * (k_[dop853::stages] + k_[0]);
    for (int i = 0; i < 4; ++i) {
      dense_[3 + i].setZero(n_);
      for (int j = 0; j < 16; ++j) {
        if (dop853::d[i][j] != 0.0) dense_[3 + i].noalias() += (h * dop853::d[i][j]) * k_[j];
      }
    }
  }

  // y at t_ + x h, 0 < x < 1.
  void interpolate(double x, Vector& y) const {
    y = dense_[6];
    for (int i = 5; i >= 0; --i) {
      // y = x (F0 + (1-x) (F1 + x (F2 + (1-x) (F3 + x (F4 + (1-x) (F5 + x F6)))))), inside out.
      y *= (i % 2 == 1) ? x : 1.0 - x;
      y += dense_[i];
    }
    y = y_ + x * y;
  }

  // Hands every output time up to t_new (within tiny) to the observer: y_new_ at t_new itself,
  // the interpolant inside the step (prepared on the first such time), y_ at the start.
  void emit_outputs_up_to(double t_new, double tiny, bool stepped, double h = 0.0) {
    bool dense_ready = false;
    const std::span<const double> times = p_.output_times;
    const auto size = static_cast<std::size_t>(n_);
    while (next_output_ < times.size() && times[next_output_] - t_new <= tiny) {
      const double t_out = times[next_output_];
      const Vector* y = &y_;
      if (stepped && t_new - t_out <= tiny) {
        y = &y_new_;
      } else if (stepped) {
        if (!dense_ready) prepare_dense_output(h);
        dense_ready = true;
        interpolate((t_out - t_) / h, work_);
        y = &work_;
      }
      ++next_output_;
      steps_since_output_ = 0;
      if (*p_.observer) (*p_.observer)(t_out, std::span<const double>(y->data(), size));
    }
  }

  const OdeProblem& p_;
  const OdeOptions& options_;
  Eigen::Index n_;
  std::array<Vector, 16> k_;     // stages; k_[12] = f at the new point
  std::array<Vector, 7> dense_;  // coefficients of the interpolant
  Vector y_, y_new_, work_;
  double t_ = 0.0;
  double segment_end_ = std::numeric_limits<double>::infinity();
  double before_segment_end_ = std::numeric_limits<double>::infinity();
  std::size_t next_output_ = 0;
  long steps_since_output_ = 0;
  NonFiniteValue bad_;
  OdeStatistics statistics_;
  DomainRetry domain_;
};

}  // namespace

OdeStatistics integrate_dop853(const OdeProblem& problem) {
  // The suite's closed loops have 6 states: that size gets fixed-size vectors.
  if (problem.dimension == 6) return Dop853<6>(problem).run();
  return Dop853<Eigen::Dynamic>(problem).run();
}

}  // namespace ctol::ode_internal
