// The Verner drivers of integrate_ode: explicit Runge-Kutta pairs with an embedded error
// estimate one order lower and a continuous extension, on fixed-size Eigen vectors for the
// suite's 6-state closed loops (like ode_dop853.cpp). One driver, templated on the tableau.
//
// verner7: J. H. Verner's "most efficient" 7(6) pair with its 7th-order interpolant, 10 stages
// per step (the last is f at the new point, the next step's first) and 6 more for the
// interpolant (of which the first is again f at the new point). Coefficients: Verner's published
// table "RKV76.IIa Efficient" (J. H. Verner, Numerically optimal Runge-Kutta pairs with
// interpolants, Numerical Algorithms 53 (2010) 383-396; the 40-digit values of his coefficient
// files, here as the nearest doubles). Step control: safety factor 0.9 and step ratio 1/3 .. 6 as
// in dop853.f, proportional-integral as in Hairer's dopri5.f (beta 0.04), for a 6th-order estimate.
// Outputs inside a step come from the interpolant OdeOptions::interpolant names: the pair's own,
// a free one from the step's stages, or a two-step quintic Hermite
// (ctol/simulation/ode_integrator.hpp).
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "ode_integrator_internal.hpp"

namespace ctol::ode_internal {
namespace {

struct Verner7Tableau {
  static constexpr const char* name = "VERNER7";
  static constexpr int order = 7;         // of the solution carried on
  static constexpr int stages = 10;       // of a step; a[stages] = b (f at the new point)
  static constexpr int all_stages = 16;   // with the interpolant's
  static constexpr int dense_degree = 7;  // y(t + x h) = y + h sum_p x^(p+1) sum_i dense[p][i] k_i
  static constexpr double c[16] = {0.0,
                                   0.005,
                                   0.10888888888888888,
                                   0.16333333333333333,
                                   0.4555,
                                   0.6095094489978381,
                                   0.884,
                                   0.925,
                                   1.0,
                                   1.0,
                                   1.0,
                                   0.29,
                                   0.125,
                                   0.25,
                                   0.53,
                                   0.79};
  static constexpr double a[16][16] = {
      {},
      {0.005},
      {-1.07679012345679, 1.185679012345679},
      {0.04083333333333333, 0.0, 0.1225},
      {0.6389139236255726, 0.0, -2.455672638223657, 2.272258714598084},
      {-2.6615773750187572, 0.0, 10.804513886456137, -8.3539146573962, 0.820487594956657},
      {6.067741434696771, 0.0, -24.711273635911084, 20.427517930788895, -1.9061579788166472,
       1.006172249242068},
      {12.054670076253203, 0.0, -49.75478495046899, 41.142888638604674, -4.461760149974004,
       2.042334822239175, -0.09834843665406108},
      {10.138146522881808, 0.0, -42.6411360317175, 35.76384003992257, -4.3480228403929075,
       2.0098622683770357, 0.3487490460338272, -0.27143900510483127},
      {-45.030072034298676, 0.0, 187.3272437654589, -154.02882369350186, 18.56465306347536,
       -7.141809679295079, 1.3088085781613785},
      {0.04715561848627222, 0.0, 0.0, 0.25750564298434153, 0.2621665397741262, 0.15216092656738558,
       0.49399691700324844, -0.29430311714032503, 0.0813174723249511},
      {0.0523222769159969, 0.0, 0.0, 0.22495861826705715, 0.017443709248776376,
       -0.007669379876829393, 0.03435896044073285, -0.0410209723009395, 0.025651133005205617, 0.0,
       -0.0160443457},
      {0.053053341257859085, 0.0, 0.0, 0.12195301011401886, 0.017746840737602496,
       -0.0005928372667681495, 0.008381833970853752, -0.01293369259698612, 0.009412056815253861,
       0.0, -0.005353253107275676, -0.06666729992455811},
      {0.03887903257436304, 0.0, 0.0, -0.0024403203308301317, -0.0013928917214672623,
       -0.00047446291558680135, 0.00039207932413159514, -0.00040554733285128004,
       0.00019897093147716726, 0.0, -0.00010278198793179169, 0.03385661513870267,
       0.1814893063199928},
      {0.05723681204690013, 0.0, 0.0, 0.22265948066761182, 0.12344864200186899, 0.04006332526666491,
       -0.05269894848581452, 0.04765971214244523, -0.02138895885042213, 0.0, 0.015193891064036402,
       0.12060546716289655, -0.022779423016187374},
      {0.051372038802756814, 0.0, 0.0, 0.5414214473439406, 0.350399806692184, 0.14193112269692182,
       0.10527377478429423, -0.031081847805874016, -0.007401883149519145, 0.0,
       -0.006377932504865363, -0.17325495908361865, -0.18228156777622026},
  };
  static constexpr double b[10] = {0.04715561848627222,
                                   0.0,
                                   0.0,
                                   0.25750564298434153,
                                   0.2621665397741262,
                                   0.15216092656738558,
                                   0.49399691700324844,
                                   -0.29430311714032503,
                                   0.0813174723249511,
                                   0.0};
  static constexpr double e[10] = {0.0025470118799310456,
                                   0.0,
                                   0.0,
                                   -0.00965839487279575,
                                   0.0420647097563969,
                                   -0.0666822437469301,
                                   0.26500974646212816,
                                   -0.29430311714032503,
                                   0.0813174723249511,
                                   -0.020295184663356284};
  static constexpr double dense[7][16] = {
      {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
      {-8.413387198332767, 0.0, 0.0, 8.754921980674396, 8.913387586637922, 5.1733120298478,
       16.79537744079696, -10.005997536098665, 2.764708833638599, 0.0, -2.1696320280163506,
       -4.890070188793804, 10.862170929551967, -11.37286691922923, -5.919778732715007,
       -10.492146197961823},
      {33.675508884490895, 0.0, 0.0, -88.4596828699771, -90.06081846893218, -52.271115900055385,
       -169.70040000059728, 101.1005433052275, -27.934602637390462, 0.0, 22.016696037569876,
       22.75407737425176, -50.542971417827104, 130.79058078246717, 63.27679965889219,
       105.35538525188011},
      {-70.80159089484886, 0.0, 0.0, 346.9017638429916, 353.1807459217058, 204.9853867374073,
       665.4937727009246, -396.47391512378437, 109.54779186137893, 0.0, -86.90152427798948,
       -30.78034218537731, 68.37148040407511, -488.65113677785604, -265.432682088738,
       -409.43975011988937},
      {80.64695108301298, 0.0, 0.0, -629.2580030059837, -640.6476819744374, -371.8306118563603,
       -1207.1638892336007, 719.1787707014183, -198.7128113064482, 0.0, 159.22388973861476,
       -2.797194317207249, 6.213326521632409, 832.2148793276441, 520.1009254140611,
       732.831448907654},
      {-47.19413969837522, 0.0, 0.0, 529.6773755604193, 539.2646279047156, 312.9880934374529,
       1016.1291515818546, -605.3681033918824, 167.26633571640318, 0.0, -135.9618306534588,
       31.369456637508403, -69.68006323194157, -664.7743368554426, -467.412109533902,
       -606.3044574733512},
      {11.133813442539243, 0.0, 0.0, -167.35886986514018, -170.38809442991547, -98.89290352172495,
       -321.06001557237494, 191.27439892797935, -52.85010499525706, 0.0, 43.792401183280006,
       -15.655927320381801, 34.776056794509195, 201.79288044241662, 155.3868452824017,
       188.0495196316683},
  };
  // The free interpolant (OdeInterpolant::free): of order 5 from the 11 values above (the 10
  // stages and f at the new point; none of order 6 exists on them), continuous with its derivative
  // across steps (y' is f at both ends), with the smallest order-6 error coefficients. Derived and
  // printed by scripts/derive_verner_free_interpolant.py.
  static constexpr int free_degree = 6;
  static constexpr double free_dense[free_degree][stages + 1] = {
      {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
      {-5.194724146010445, 0.0, 0.0, 6.904521561879825, -2.0810953059505053, -0.253605197009823,
       1.2398750591071228, 0.08403235007222987, 0.9223365539769091, 0.37865912393237383, -2.0},
      {10.665640792011645, 0.0, 0.0, -19.886324753638434, 12.176140319205025, 0.4163703906793472,
       -4.970602613248341, -3.2443060277585154, -3.0857268102702458, -2.0711912969790487, 10.0},
      {-9.402007296835377, 0.0, 0.0, 20.00885747092868, -15.925510760395046, -0.1944733418514577,
       8.66058131447485, 5.386885223944015, 3.34226852172016, 3.123398868017152, -15.0},
      {2.868922512595401, 0.0, 0.0, -6.431793070555527, 5.219981025621701, 1.067221859108573,
       -4.404873523613342, -3.1428004677437196, -0.6287979945886281, -1.5478603408270242, 7.0},
      {0.10932375672507917, 0.0, 0.0, -0.33775556563025033, 0.8726512612929419, -0.8833527843592587,
       -0.030983319716915148, 0.6218858043455171, -0.46876279851342073, 0.11699364585647304, 0.0},
  };
};

// Step-size control of dop853.f: safety factor, step ratio bounds 1/3 .. 6.
inline constexpr double safety = 0.9, shrink_limit = 1.0 / 3.0, growth_limit = 6.0;

template <class Tableau, int N>
class ExplicitRungeKutta {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  static constexpr int stages = Tableau::stages;
  // The local error of the embedded solution is of order `order`: h scales as error^(1/order).
  static constexpr double error_exponent = 1.0 / Tableau::order;
  static constexpr double pi_beta = 0.04;
  static constexpr double pi_exponent = error_exponent - 0.75 * pi_beta;

  explicit ExplicitRungeKutta(const OdeProblem& problem)
      : p_(problem), options_(*problem.options), n_(static_cast<Eigen::Index>(problem.dimension)) {
    for (Vector& k : k_) k.setZero(n_);
    for (Vector& f : dense_) f.setZero(n_);
    y_ = Eigen::Map<const Vector>(problem.y0.data(), n_);
    y_new_.setZero(n_);
    work_.setZero(n_);
    y_before_.setZero(n_);
    f_before_.setZero(n_);
    for (Vector& d : hermite_) d.setZero(n_);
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
  // other drivers.
  void evaluate(double t, const Vector& y, Vector& dydt) {
    const auto size = static_cast<std::size_t>(n_);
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
    throw_integration_error(Tableau::name, t_, flag, bad_, message,
                            std::span<const double>(y_.data(), static_cast<std::size_t>(n_)));
  }

  // One segment [t_, stop]: f restarts at t_ (right-continuous), steps end exactly on stop.
  void integrate_segment(double stop, double tiny) {
    segment_end_ = stop;
    h_before_ = 0.0;  // the Hermite interpolant has no step before in this segment yet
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
      // Proportional-integral control (Hairer's dopri5 with beta = 0.04): the last accepted
      // error damps the step changes, which saves rejected steps.
      const double ratio = error > 0.0 ? safety * std::pow(error, -pi_exponent) *
                                             std::pow(last_accepted_error_, pi_beta)
                                       : growth_limit;
      if (error <= 1.0) {
        ++statistics_.steps;
        emit_outputs_up_to(t_new, tiny, true, h);
        if (options_.interpolant == OdeInterpolant::hermite) {
          y_before_ = y_;
          f_before_ = k_[0];
          h_before_ = h;
        }
        y_.swap(y_new_);
        k_[0].swap(k_[stages]);
        t_ = t_new;
        last_accepted_error_ = std::max(error, 1e-4);
        double next = h * std::clamp(ratio, shrink_limit, growth_limit);
        if (rejected) next = std::min(next, h);
        h = limit_step(domain_.next_step(t_, next));
        rejected = false;
      } else {
        ++statistics_.error_test_failures;
        h *= std::max(shrink_limit, safety * std::pow(error, -error_exponent));
        rejected = true;
      }
    }
  }

  // The step's stages and error and, when the error accepts it, f at its end: every evaluation of
  // f that a step too long can take outside the domain of f.
  double attempt_step(double h, double t_new) {
    compute_stages(h);
    const double error = error_norm(h);
    if (error <= 1.0) evaluate(t_new, y_new_, k_[stages]);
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
    const double h1 = (d1 <= 1e-15 && d2 <= 1e-15)
                          ? std::max(1e-6, h0 * 1e-3)
                          : std::pow(0.01 / std::max(d1, d2), error_exponent);
    return limit_step(std::min({100.0 * h0, h1, interval}));
  }

  // target = start + sum_{j < count} (h w(j)) k_j, skipping the zero weights, in the order of j
  // (so every stage sum keeps its bits). The indices are constants: the sum is unrolled, the
  // zero terms vanish at compile time, and for the fixed size it stays in registers and is
  // stored once.
  template <int count, class Weight>
  [[gnu::flatten]] void weighted_sum(const Vector& start, double h, Weight w,
                                     Vector& target) const {
    auto add_terms = [&](Vector& sum) {
      [&]<int... j>(std::integer_sequence<int, j...>) {
        ((w(j) != 0.0 ? void(sum.noalias() += (h * w(j)) * k_[j]) : void()), ...);
      }
      (std::make_integer_sequence<int, count>{});
    };
    if constexpr (N == Eigen::Dynamic) {
      target = start;
      add_terms(target);
    } else {
      Vector sum = start;
      add_terms(sum);
      target = sum;
    }
  }

  // target = y_ + h sum_j a[s][j] k_j over the stages before s.
  template <int s>
  void stage_state(double h, Vector& target) const {
    weighted_sum<s>(
        y_, h, [](int j) { return Tableau::a[s][j]; }, target);
  }

  // Stages first .. last - 1: the state of each, then f there into k_[s].
  template <int first, int last>
  void compute_stage_range(double h) {
    [&]<int... i>(std::integer_sequence<int, i...>) {
      ((stage_state<first + i>(h, work_),
        evaluate(t_ + Tableau::c[first + i] * h, work_, k_[first + i])),
       ...);
    }
    (std::make_integer_sequence<int, last - first>{});
  }

  // Stages 2..stages and the solution y_new_ = y_ + h sum b_j k_j.
  void compute_stages(double h) {
    compute_stage_range<1, stages>(h);
    stage_state<stages>(h, y_new_);
  }

  // The weighted RMS norm of the difference of the two solutions.
  double error_norm(double h) const {
    const double rtol = options_.relative_tolerance, atol = options_.absolute_tolerance;
    const Vector scale = (y_.cwiseAbs().cwiseMax(y_new_.cwiseAbs()) * rtol).array() + atol;
    Vector error;
    weighted_sum<stages>(
        Vector::Zero(n_), h, [](int j) { return Tableau::e[j]; }, error);
    return std::sqrt(error.cwiseQuotient(scale).squaredNorm() / static_cast<double>(n_));
  }

  // The extra stages and the coefficients of the interpolant of the last step (k_[stages] is f
  // at its end).
  void prepare_dense_output(double h) {
    compute_stage_range<stages + 1, Tableau::all_stages>(h);
    [&]<int... p>(std::integer_sequence<int, p...>) {
      (weighted_sum<Tableau::all_stages>(
           Vector::Zero(n_), h, [](int j) { return Tableau::dense[p][j]; }, dense_[p]),
       ...);
    }
    (std::make_integer_sequence<int, Tableau::dense_degree>{});
  }

  // The quintic Hermite interpolant of the last step in x = (t - t_) / h through y and h f at
  // x = 0 and 1 and at x = -r, the start of the step before (r = its length / h): Newton's divided
  // differences on the nodes 0, 0, 1, 1, -r, -r, with y_ + x hf(0) + x^2 [d012 + (x - 1) (d0123
  // + (x - 1) (d01234 + (x + r) d012345))]. Its error is y^(6) x^2 (x - 1)^2 (x + r)^2 h^6 / 720.
  void prepare_hermite_output(double h) {
    const double r = h_before_ / h;
    const Vector g0 = h * k_[0], g1 = h * k_[stages], g_before = h * f_before_;
    const Vector chord = y_new_ - y_;                            // [0, 1]
    const Vector chord_before = (y_new_ - y_before_) / (1 + r);  // [1, -r]
    const Vector d012 = chord - g0, d123 = g1 - chord;
    const Vector d234 = (g1 - chord_before) / (1 + r), d345 = (chord_before - g_before) / (1 + r);
    const Vector d0123 = d123 - d012, d1234 = (d123 - d234) / r, d2345 = (d234 - d345) / (1 + r);
    const Vector d01234 = (d0123 - d1234) / r, d12345 = (d1234 - d2345) / r;
    hermite_ = {g0, d012, d0123, d01234, (d01234 - d12345) / r};
    hermite_r_ = r;
  }

  // The coefficients of the free interpolant of the last step: no evaluations.
  void prepare_free_output(double h) {
    [&]<int... p>(std::integer_sequence<int, p...>) {
      (weighted_sum<stages + 1>(
           Vector::Zero(n_), h, [](int j) { return Tableau::free_dense[p][j]; }, dense_[p]),
       ...);
    }
    (std::make_integer_sequence<int, Tableau::free_degree>{});
  }

  // The interpolant of the last step that the options ask for (the Hermite one needs a step
  // before it in this segment; without one the pair's own serves).
  void prepare_output(double h) {
    prepared_ = options_.interpolant;
    if (prepared_ == OdeInterpolant::hermite && h_before_ == 0.0)
      prepared_ = OdeInterpolant::method;
    switch (prepared_) {
      case OdeInterpolant::free:
        prepare_free_output(h);
        break;
      case OdeInterpolant::hermite:
        prepare_hermite_output(h);
        break;
      case OdeInterpolant::method:
        prepare_dense_output(h);
        break;
    }
  }

  // y at t_ + x h, 0 < x < 1, from what prepare_output made.
  void interpolate(double x, Vector& y) const {
    if (prepared_ == OdeInterpolant::hermite) {
      y = hermite_[4];
      y *= x + hermite_r_;
      y += hermite_[3];
      y *= x - 1.0;
      y += hermite_[2];
      y *= x - 1.0;
      y += hermite_[1];
      y *= x * x;
      y += x * hermite_[0];
      y += y_;
      return;
    }
    if (prepared_ == OdeInterpolant::free) {
      horner<Tableau::free_degree>(x, y);
    } else {
      horner<Tableau::dense_degree>(x, y);
    }
  }

  // The pair's own interpolant or the free one: y_ + x (D0 + x (D1 + ... + x D(terms - 1))).
  template <int terms>
  void horner(double x, Vector& y) const {
    y = dense_[terms - 1];
    for (int p = terms - 2; p >= 0; --p) {
      y *= x;
      y += dense_[p];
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
        if (!dense_ready) prepare_output(h);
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
  std::array<Vector, Tableau::all_stages> k_;         // stages; k_[stages] = f at the new point
  std::array<Vector, Tableau::dense_degree> dense_;   // coefficients of the interpolant
  OdeInterpolant prepared_ = OdeInterpolant::method;  // what prepare_output made
  // OdeInterpolant::hermite: y and f at the start of the step before, its length (0: none in this
  // segment), and the interpolant's coefficients.
  Vector y_before_, f_before_;
  double h_before_ = 0.0, hermite_r_ = 0.0;
  std::array<Vector, 5> hermite_;
  Vector y_, y_new_, work_;
  double t_ = 0.0;
  double last_accepted_error_ = 1e-4;
  double segment_end_ = std::numeric_limits<double>::infinity();
  double before_segment_end_ = std::numeric_limits<double>::infinity();
  std::size_t next_output_ = 0;
  long steps_since_output_ = 0;
  NonFiniteValue bad_;
  OdeStatistics statistics_;
  DomainRetry domain_;
};

}  // namespace

OdeStatistics integrate_verner7(const OdeProblem& problem) {
  // The suite's closed loops have 6 states: that size gets fixed-size vectors.
  if (problem.dimension == 6) return ExplicitRungeKutta<Verner7Tableau, 6>(problem).run();
  return ExplicitRungeKutta<Verner7Tableau, Eigen::Dynamic>(problem).run();
}

}  // namespace ctol::ode_internal
