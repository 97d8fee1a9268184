// The pitch row implied by the printed gains (docs/reconstruction.md, Calibration targets).
#include <catch2/catch.hpp>

#include "ctol/control/gain_fit.hpp"
#include "ctol/foundation/errors.hpp"

using namespace ctol;

TEST_CASE("gain fit: recovers a known pitch row from its own LQR gains", "[gain_fit]") {
  const Eigen::Vector3d row(-3.0, 40.0, -1.5);
  const double b4 = -4.3;
  const Eigen::Vector4d B(0, 1, 0, b4);
  const LqrWeights weights;
  const Eigen::Vector4d k =
      design_lqr(nominal_a(row), B, weights.Q, Eigen::Matrix<double, 1, 1>(weights.R)).K.row(0);
  const PitchRowFit fit = fit_pitch_row_to_gains(k, b4, Eigen::Vector3d(-2.0, 45.0, -1.0));
  CHECK((fit.a - row).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(fit.max_gain_difference < 1e-9);
}

TEST_CASE("gain fit: the printed gains come from a42 = +3.349, a43 = 42.64, a44 = 0.140",
          "[gain_fit]") {
  const PitchRowFit fit =
      fit_pitch_row_to_gains(printed_k(), -1.0 / 0.23, Eigen::Vector3d(-3.2, 42.6, -2.1));
  CHECK(fit.max_gain_difference < 5e-5);  // half a unit of the printed last digit
  CHECK(fit.a[0] == Approx(3.349).margin(2e-3));
  CHECK(fit.a[1] == Approx(42.64).margin(2e-2));
  CHECK(fit.a[2] == Approx(0.140).margin(2e-3));
}

TEST_CASE("gain fit: a target no pitch row reaches is a DesignError, not an answer", "[gain_fit]") {
  // k1 = -sqrt(q1/R) for every system (24): k1 = -1 cannot be matched. A fit without the check
  // would return after 17 iterations with max |k - target| = 1.24 and no error.
  Eigen::Vector4d target = printed_k();
  target[0] = -1.0;
  CHECK_THROWS_AS(fit_pitch_row_to_gains(target, -1.0 / 0.23, Eigen::Vector3d(-3.2, 42.6, -2.1)),
                  DesignError);
  CHECK_THROWS_WITH(fit_pitch_row_to_gains(target, -1.0 / 0.23, Eigen::Vector3d(-3.2, 42.6, -2.1)),
                    Catch::Matchers::Contains("did not converge") &&
                        Catch::Matchers::Contains("> tolerance 0.0001"));
  // The same target within a tolerance that admits the unreachable part converges.
  CHECK(fit_pitch_row_to_gains(target, -1.0 / 0.23, Eigen::Vector3d(-3.2, 42.6, -2.1), {}, 2.0)
            .max_gain_difference > 1.0);
}
