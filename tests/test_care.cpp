// CARE solver and LQR design: closed forms, the paper's 4x4 gain, random systems, every error.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Dense>

#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/care.hpp"
#include "ctol/linalg/eigenvalues.hpp"

namespace {

using Catch::Matchers::Contains;
using Eigen::MatrixXd;

// Both the exception type and the message, so each error case is told apart.
#define REQUIRE_CARE_THROWS(expr, type, text)  \
  do {                                         \
    REQUIRE_THROWS_AS(expr, type);             \
    REQUIRE_THROWS_WITH(expr, Contains(text)); \
  } while (false)

MatrixXd mat(Eigen::Index rows, Eigen::Index cols, std::initializer_list<double> values) {
  MatrixXd m(rows, cols);
  auto it = values.begin();
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) m(i, j) = *it++;
  }
  return m;
}

MatrixXd eye(Eigen::Index n) {
  return MatrixXd::Identity(n, n);
}

// Recomputed here rather than trusting the solver's figure: in long double, and with
// P G P = (B'P)' R^-1 (B'P), as P * G * P loses everything to cancellation once ||P|| is huge
// and B'P is not (it put 1e-4 on solutions whose true residual is 1e-11).
double care_residual(const MatrixXd& A_d, const MatrixXd& B_d, const MatrixXd& Q_d,
                     const MatrixXd& R_d, const MatrixXd& P_d) {
  using MatrixXld = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const MatrixXld A = A_d.cast<long double>(), B = B_d.cast<long double>();
  const MatrixXld Q = Q_d.cast<long double>(), R = R_d.cast<long double>();
  const MatrixXld P = P_d.cast<long double>();
  const MatrixXld BtP = B.transpose() * P;
  const MatrixXld PGP = BtP.transpose() * R.llt().solve(BtP);
  const MatrixXld res = A.transpose() * P + P * A - PGP + Q;
  return static_cast<double>(res.norm() /
                             ((A.transpose() * P).norm() + (P * A).norm() + PGP.norm() + Q.norm()));
}

bool hurwitz(const MatrixXd& M) {
  return (ctol::eigenvalues(M).values.real().array() < 0.0).all();
}

struct Aircraft {
  MatrixXd A = mat(4, 4, {0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 3.349, 42.64, 0.140});
  MatrixXd B = mat(4, 1, {0, 1, 0, -4.348});
  MatrixXd Q = Eigen::Vector4d(0.5, 5, 1, 1).asDiagonal();
  MatrixXd R = mat(1, 1, {0.1});
};

// mt19937's output is fixed by the standard (distributions are not): portable random numbers.
struct Uniform {
  std::mt19937 gen;
  explicit Uniform(std::uint32_t seed) : gen(seed) {}
  double operator()() { return (static_cast<double>(gen()) + 0.5) / 4294967296.0 * 2.0 - 1.0; }
  MatrixXd matrix(Eigen::Index rows, Eigen::Index cols) {
    MatrixXd m(rows, cols);
    for (Eigen::Index j = 0; j < cols; ++j) {
      for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = (*this)();
    }
    return m;
  }
};

}  // namespace

TEST_CASE("care: double integrator matches the closed form") {
  const MatrixXd A = mat(2, 2, {0, 1, 0, 0});
  const MatrixXd B = mat(2, 1, {0, 1});
  const double s3 = std::sqrt(3.0);
  const ctol::CareSolution sol = ctol::solve_care(A, B, eye(2), eye(1));
  CHECK((sol.P - mat(2, 2, {s3, 1, 1, s3})).norm() < 1e-12);
  CHECK(sol.relative_residual < 1e-14);

  const ctol::LqrDesign lqr = ctol::design_lqr(A, B, eye(2), eye(1));
  CHECK((lqr.K - mat(1, 2, {1, s3})).norm() < 1e-12);
  // s^2 + sqrt3 s + 1: s = (-sqrt3 +- i) / 2.
  for (Eigen::Index i = 0; i < 2; ++i) {
    CHECK(lqr.closed_loop_eigenvalues(i).real() == Approx(-s3 / 2).epsilon(1e-12));
    CHECK(std::abs(lqr.closed_loop_eigenvalues(i).imag()) == Approx(0.5).epsilon(1e-12));
  }
}

TEST_CASE("care: scalar systems match the closed form") {
  const double b = 2.0, q = 3.0, r = 0.5;
  for (const double a : {-1.5, 2.5}) {  // stable and unstable
    CAPTURE(a);
    const double p = (a * r + std::sqrt(a * a * r * r + b * b * q * r)) / (b * b);
    const ctol::LqrDesign lqr =
        ctol::design_lqr(mat(1, 1, {a}), mat(1, 1, {b}), mat(1, 1, {q}), mat(1, 1, {r}));
    CHECK(lqr.P(0, 0) == Approx(p).epsilon(1e-13));
    CHECK(lqr.K(0, 0) == Approx(b * p / r).epsilon(1e-13));
    CHECK(lqr.closed_loop_eigenvalues(0).real() == Approx(a - b * b * p / r).epsilon(1e-13));
    CHECK(lqr.care_relative_residual < 1e-14);
  }
}

TEST_CASE("care: 4x4 aircraft LQR reproduces the published gain") {
  const Aircraft ac;
  const ctol::LqrDesign lqr = ctol::design_lqr(ac.A, ac.B, ac.Q, ac.R);

  CHECK(lqr.care_relative_residual < 1e-10);
  CHECK(care_residual(ac.A, ac.B, ac.Q, ac.R, lqr.P) < 1e-10);
  CHECK(lqr.P == lqr.P.transpose());
  CHECK(lqr.P.llt().info() == Eigen::Success);  // positive definite
  CHECK(hurwitz(ac.A - ac.B * lqr.K));
  CHECK((lqr.K - ac.R.inverse() * ac.B.transpose() * lqr.P).norm() < 1e-12 * lqr.K.norm());

  // The published gain is R^-1 B' P itself (no sign flip), for the law u = -K x: A - B K_pub is
  // Hurwitz while A + B K_pub is not. Agreement is to ~6e-5 relative (3e-3 on the largest
  // entry), the paper's rounding of the model data.
  const MatrixXd published = mat(1, 4, {-2.2361, -12.2245, -51.9616, -8.6262});
  for (Eigen::Index i = 0; i < 4; ++i) {
    CAPTURE(i);
    CHECK(lqr.K(0, i) == Approx(published(0, i)).epsilon(1e-4));
  }
  CHECK(hurwitz(ac.A - ac.B * published));
  CHECK_FALSE(hurwitz(ac.A + ac.B * published));

  // solve_care gives the same P.
  const ctol::CareSolution sol = ctol::solve_care(ac.A, ac.B, ac.Q, ac.R);
  CHECK(sol.P == lqr.P);
  CHECK(sol.relative_residual == lqr.care_relative_residual);
}

TEST_CASE("care: fixed-size and dynamic code paths agree") {
  // [B B] with R = 2 r I has the same B R^-1 B' as (B, r), but runs on dynamic types.
  const Aircraft ac;
  MatrixXd B2(4, 2);
  B2 << ac.B, ac.B;
  const ctol::CareSolution fixed = ctol::solve_care(ac.A, ac.B, ac.Q, ac.R);
  const ctol::CareSolution dynamic = ctol::solve_care(ac.A, B2, ac.Q, 2.0 * ac.R(0, 0) * eye(2));
  CHECK((fixed.P - dynamic.P).norm() < 1e-12 * fixed.P.norm());
}

TEST_CASE("care: stable uncontrollable and unobservable modes are allowed") {
  // Mode -1 is neither controlled nor weighted; mode +1 is the scalar problem a = b = q = r = 1.
  const ctol::LqrDesign lqr = ctol::design_lqr(mat(2, 2, {-1, 0, 0, 1}), mat(2, 1, {0, 1}),
                                               mat(2, 2, {0, 0, 0, 1}), eye(1));
  CHECK((lqr.P - mat(2, 2, {0, 0, 0, 1 + std::sqrt(2.0)})).norm() < 1e-12);
  CHECK(hurwitz(mat(2, 2, {-1, 0, 0, 1}) - mat(2, 1, {0, 1}) * lqr.K));
}

TEST_CASE("care: random stabilisable systems") {
  Uniform u(20240601u);
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Index n = 1 + trial % 7;
    const Eigen::Index m = 1 + (trial / 7) % 3;
    const Eigen::Index p = 1 + static_cast<Eigen::Index>(u.gen() % static_cast<unsigned>(n));
    CAPTURE(trial, n, m, p);
    const MatrixXd A = 2.0 * u.matrix(n, n);  // a mix of stable and unstable
    const MatrixXd B = u.matrix(n, m);        // generically controllable
    const MatrixXd C = u.matrix(p, n);        // Q = C'C, singular when p < n
    const MatrixXd Q = C.transpose() * C;
    const MatrixXd D = u.matrix(m, m);
    const MatrixXd R = D.transpose() * D + 0.1 * eye(m);

    const ctol::LqrDesign lqr = ctol::design_lqr(A, B, Q, R);
    CHECK(lqr.care_relative_residual < 1e-10);
    CHECK(care_residual(A, B, Q, R, lqr.P) < 1e-10);
    CHECK(lqr.P == lqr.P.transpose());
    // P positive semidefinite: every eigenvalue above -1e-10 |P|, i.e. P + 1e-10 |P| I positive
    // definite (by Cholesky: no eigensolver to compile here).
    CHECK((lqr.P + 1e-10 * lqr.P.norm() * eye(n)).llt().info() == Eigen::Success);
    CHECK(hurwitz(A - B * lqr.K));
    CHECK((lqr.closed_loop_eigenvalues.real().array() < 0.0).all());
  }
}

TEST_CASE("care: badly scaled random systems need the Newton refinement") {
  // A small against B R^-1 B' and Q: slow closed-loop poles against ||H||. The sign iteration
  // alone leaves residuals of 1e-12 to 1e-4 on these (4 of the 40 over 1e-8); with the Newton
  // steps the independent residual (long double) is at most 6.1e-11 (trial 4, n = 8, measured).
  // The solver's own figure, in double, reads up to 1.1e-10 there: it is held to this test's
  // original bound 1e-9, the independent residual to 1e-10.
  Uniform u(77u);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index n = 4 + trial % 7;
    CAPTURE(trial, n);
    const MatrixXd A = 0.01 * u.matrix(n, n);
    const MatrixXd B = u.matrix(n, 1);
    const MatrixXd C = u.matrix(n, n);
    const MatrixXd Q = C.transpose() * C;
    const MatrixXd R = mat(1, 1, {0.01 + std::abs(u())});
    const ctol::LqrDesign lqr = ctol::design_lqr(A, B, Q, R);
    CHECK(lqr.care_relative_residual < 1e-9);
    CHECK(care_residual(A, B, Q, R, lqr.P) < 1e-10);
    CHECK(hurwitz(A - B * lqr.K));
  }
}

TEST_CASE("care: dimension and finiteness errors") {
  const Aircraft ac;
  SECTION("empty A") {
    REQUIRE_CARE_THROWS(ctol::solve_care(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(0, 0), eye(1)),
                        ctol::InputError, "A must be square and non-empty, got 0x0");
  }
  SECTION("A not square") {
    REQUIRE_CARE_THROWS(ctol::solve_care(MatrixXd::Zero(4, 3), ac.B, ac.Q, ac.R), ctol::InputError,
                        "A must be square and non-empty, got 4x3");
  }
  SECTION("B rows") {
    REQUIRE_CARE_THROWS(ctol::solve_care(ac.A, MatrixXd::Ones(3, 1), ac.Q, ac.R), ctol::InputError,
                        "B must have 4 rows (A is 4x4), got 3x1");
  }
  SECTION("B without columns") {
    REQUIRE_CARE_THROWS(ctol::solve_care(ac.A, MatrixXd(4, 0), ac.Q, MatrixXd(0, 0)),
                        ctol::InputError, "B has no columns (4x0)");
  }
  SECTION("Q size") {
    REQUIRE_CARE_THROWS(ctol::solve_care(ac.A, ac.B, eye(3), ac.R), ctol::InputError,
                        "Q must be 4x4 (the size of A), got 3x3");
  }
  SECTION("R size") {
    REQUIRE_CARE_THROWS(ctol::design_lqr(ac.A, ac.B, ac.Q, eye(2)), ctol::InputError,
                        "R must be 1x1 (B has 1 columns), got 2x2");
  }
  SECTION("non-finite entry") {
    MatrixXd A = ac.A;
    A(2, 3) = std::nan("");
    REQUIRE_CARE_THROWS(ctol::solve_care(A, ac.B, ac.Q, ac.R), ctol::InputError,
                        "A has a NaN or infinite entry");
  }
}

TEST_CASE("care: Q or R not symmetric") {
  const Aircraft ac;
  MatrixXd Q = ac.Q;
  Q(0, 1) = 0.3;
  REQUIRE_CARE_THROWS(ctol::solve_care(ac.A, ac.B, Q, ac.R), ctol::InputError,
                      "Q is not symmetric");
  const MatrixXd B2 = MatrixXd::Ones(4, 2);
  REQUIRE_CARE_THROWS(ctol::solve_care(ac.A, B2, ac.Q, mat(2, 2, {1, 0.5, 0, 1})), ctol::InputError,
                      "R is not symmetric");
}

TEST_CASE("care: R not positive definite") {
  const Aircraft ac;
  REQUIRE_CARE_THROWS(ctol::solve_care(ac.A, ac.B, ac.Q, mat(1, 1, {0.0})), ctol::InputError,
                      "R is not positive definite (smallest eigenvalue 0)");
  REQUIRE_CARE_THROWS(ctol::solve_care(ac.A, ac.B, ac.Q, mat(1, 1, {-0.1})), ctol::InputError,
                      "R is not positive definite (smallest eigenvalue -0.1)");
  REQUIRE_CARE_THROWS(ctol::solve_care(ac.A, MatrixXd::Ones(4, 2), ac.Q, mat(2, 2, {1, 2, 2, 1})),
                      ctol::InputError, "R is not positive definite (smallest eigenvalue -1)");
}

TEST_CASE("care: Q not positive semidefinite") {
  const MatrixXd A = mat(2, 2, {0, 1, 0, 0});
  const MatrixXd B = mat(2, 1, {0, 1});
  // Diagonal Q takes a shortcut, full Q the eigen-decomposition: test both.
  REQUIRE_CARE_THROWS(ctol::solve_care(A, B, mat(2, 2, {1, 0, 0, -0.5}), eye(1)), ctol::InputError,
                      "Q is not positive semidefinite (smallest eigenvalue -0.5)");
  REQUIRE_CARE_THROWS(ctol::solve_care(A, B, mat(2, 2, {1, 2, 2, 1}), eye(1)), ctol::InputError,
                      "Q is not positive semidefinite (smallest eigenvalue -1)");
}

TEST_CASE("care: (A, B) not stabilisable") {
  SECTION("unstable real mode") {
    REQUIRE_CARE_THROWS(
        ctol::design_lqr(mat(2, 2, {1, 0, 0, -1}), mat(2, 1, {0, 1}), eye(2), eye(1)),
        ctol::DesignError, "(A, B) is not stabilisable: eigenvalue 1 of A");
  }
  SECTION("marginal mode on the axis") {
    REQUIRE_CARE_THROWS(
        ctol::design_lqr(mat(2, 2, {0, 0, 0, -1}), mat(2, 1, {0, 1}), eye(2), eye(1)),
        ctol::DesignError, "(A, B) is not stabilisable: eigenvalue 0 of A");
  }
  SECTION("unstable oscillation") {
    const MatrixXd A = mat(3, 3, {0.1, 1, 0, -1, 0.1, 0, 0, 0, -1});
    REQUIRE_CARE_THROWS(ctol::design_lqr(A, mat(3, 1, {0, 0, 1}), eye(3), eye(1)),
                        ctol::DesignError, "(A, B) is not stabilisable: eigenvalue 0.1+1i of A");
  }
}

TEST_CASE("care: (A, Q^1/2) not detectable") {
  SECTION("diagonal Q") {
    REQUIRE_CARE_THROWS(ctol::design_lqr(mat(2, 2, {1, 0, 0, -1}), mat(2, 1, {1, 1}),
                                         mat(2, 2, {0, 0, 0, 1}), eye(1)),
                        ctol::DesignError, "(A, Q^(1/2)) is not detectable: eigenvalue 1 of A");
  }
  SECTION("full Q") {
    // Unstable eigenvector (1, -1) of A lies in the kernel of Q.
    REQUIRE_CARE_THROWS(ctol::design_lqr(mat(2, 2, {0, -1, -1, 0}), mat(2, 1, {1, 0}),
                                         mat(2, 2, {1, 1, 1, 1}), eye(1)),
                        ctol::DesignError, "(A, Q^(1/2)) is not detectable: eigenvalue 1 of A");
  }
  SECTION("Q = 0 with a marginal mode") {
    REQUIRE_CARE_THROWS(
        ctol::design_lqr(mat(2, 2, {0, 1, -1, 0}), mat(2, 1, {0, 1}), MatrixXd::Zero(2, 2), eye(1)),
        ctol::DesignError, "(A, Q^(1/2)) is not detectable: eigenvalue 0+1i of A");
  }
}

TEST_CASE("care: Hamiltonian eigenvalues numerically on the imaginary axis") {
  // Exactly on the axis needs an uncontrollable or unobservable marginal mode, caught above;
  // these pass the PBH tests yet put Hamiltonian eigenvalues within rounding of the axis.
  const MatrixXd oscillator = mat(2, 2, {0, 1, -1, 0});
  SECTION("state weight negligible against A and B R^-1 B'") {
    // Closed-loop poles -7e-13 +- i, ||H||_F = 2.2.
    REQUIRE_CARE_THROWS(ctol::design_lqr(oscillator, mat(2, 1, {0, 1}), 1e-24 * eye(2), eye(1)),
                        ctol::DesignError,
                        "the Hamiltonian has eigenvalue -7.07107e-13+1i on or numerically at");
  }
  SECTION("oscillation barely controllable") {
    // The sign iteration cannot split the nearly coalescing eigenvalues near +-i.
    const MatrixXd A = mat(3, 3, {0, 1, 0, -1, 0, 0, 0, 0, -1});
    REQUIRE_CARE_THROWS(ctol::design_lqr(A, mat(3, 1, {0, 1e-9, 1}), eye(3), eye(1)),
                        ctol::DesignError, "on or numerically at the imaginary axis");
  }
}
