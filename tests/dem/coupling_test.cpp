// Two-way coupling (dem/coupling.hpp): delta_twoway against a direct count of the 27 cells,
// force conservation of the spreading, interpolation of the DNS fields against the analytic
// Taylor-Green vortex, and the spectral point evaluation of grad u.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "dem/coupling.hpp"
#include "dem/system.hpp"
#include "flow/initial_conditions.hpp"

using namespace agglo;
using agglo::dem::Vec3;

namespace {
constexpr double kTwoPi = 6.283185307179586;

// n_bi by definition: the 27 cells around the cell containing X, each contributing its 8 nodes.
std::map<std::size_t, int> count_cells_directly(const Vec3& x, int n) {
  const double dx = kTwoPi / n;
  std::map<std::size_t, int> count;
  int home[3];
  for (int d = 0; d < 3; ++d) {
    double q = x[d] / dx;
    q -= std::floor(q / n) * n;
    home[d] = static_cast<int>(std::floor(q));
  }
  auto wrap = [n](int i) { return ((i % n) + n) % n; };
  for (int ca = -1; ca <= 1; ++ca)
    for (int cb = -1; cb <= 1; ++cb)
      for (int cc = -1; cc <= 1; ++cc)
        for (int na = 0; na <= 1; ++na)
          for (int nb = 0; nb <= 1; ++nb)
            for (int nc = 0; nc <= 1; ++nc) {
              const std::size_t idx =
                  (static_cast<std::size_t>(wrap(home[0] + ca + na)) * n + wrap(home[1] + cb + nb)) * n +
                  wrap(home[2] + cc + nc);
              ++count[idx];
            }
  return count;
}

std::vector<Vec3> random_points(std::size_t count, std::uint64_t seed, double lo = 0.0, double hi = kTwoPi) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<Vec3> x(count);
  for (auto& p : x) p = Vec3(u(rng), u(rng), u(rng));
  return x;
}
}  // namespace

TEST(DeltaTwoWay, CountsAreTheCellsOfNBAndSumToNgNb) {
  const int n = 16;
  auto points = random_points(200, 7, -10.0, 20.0);  // periodic images included
  points.push_back(Vec3(0.0, 0.0, 0.0));              // on a node
  points.push_back(Vec3(kTwoPi - 1e-12, 1e-300, 3.0));  // at the edges of the box
  for (const Vec3& x : points) {
    const auto s = dem::delta_twoway_stencil(x, n, kTwoPi);
    const auto direct = count_cells_directly(x, n);
    int sum = 0;
    double weight_sum = 0.0;
    std::map<std::size_t, int> from_stencil;
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        for (int c = 0; c < 4; ++c) {
          const std::size_t idx = (static_cast<std::size_t>(s.node[0][a]) * n + s.node[1][b]) * n + s.node[2][c];
          from_stencil[idx] += dem::delta_twoway_count(s, a, b, c);
          sum += dem::delta_twoway_count(s, a, b, c);
          weight_sum += dem::delta_twoway_weight(s, a, b, c);
        }
    EXPECT_EQ(sum, dem::kTwoWayCells * dem::kNodesPerCell);  // exactly 216: the weights sum to one
    EXPECT_NEAR(weight_sum, 1.0, 4e-16);                    // and in floating point to round-off
    EXPECT_EQ(from_stencil, direct);
  }
}

TEST(DeltaTwoWay, SpreadingConservesTheTotalForce) {
  const int n = 16;
  const std::size_t cells = static_cast<std::size_t>(n) * n * n;
  std::vector<double> fx(cells, 0.0), fy(cells, 0.0), fz(cells, 0.0);
  const auto x = random_points(500, 11);
  const auto f = random_points(500, 12, -1.0, 1.0);
  const double rho = 1.7;
  dem::spread_particle_forces(x, f, n, kTwoPi, rho, {fx.data(), fy.data(), fz.data()});
  Vec3 total_particles = Vec3::Zero();
  for (const Vec3& v : f) total_particles += v;
  Vec3 total_fluid = Vec3::Zero();
  const double cell = std::pow(kTwoPi / n, 3);
  for (std::size_t i = 0; i < cells; ++i) total_fluid += rho * cell * Vec3(fx[i], fy[i], fz[i]);
  // Newton's third law: the fluid receives exactly minus what the particles receive.
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(total_fluid[c], -total_particles[c], 1e-13);
  // The force of one particle stays inside its 4^3 nodes with weight n_bi/216.
  std::fill(fx.begin(), fx.end(), 0.0);
  std::fill(fy.begin(), fy.end(), 0.0);
  std::fill(fz.begin(), fz.end(), 0.0);
  const Vec3 x0(1.0, 2.0, 3.0);
  dem::spread_particle_forces({x0}, {Vec3(216.0, 0.0, 0.0)}, n, kTwoPi, 1.0, {fx.data(), fy.data(), fz.data()});
  const auto direct = count_cells_directly(x0, n);
  std::size_t nonzero = 0;
  for (std::size_t i = 0; i < cells; ++i) {
    if (fx[i] == 0.0) continue;
    ++nonzero;
    ASSERT_TRUE(direct.count(i));
    EXPECT_NEAR(-fx[i] * cell, direct.at(i), 1e-12);
  }
  EXPECT_EQ(nonzero, 64u);
  EXPECT_THROW(dem::spread_particle_forces(x, {}, n, kTwoPi, 1.0, {fx.data(), fy.data(), fz.data()}),
               std::invalid_argument);
}

TEST(DeltaTwoWay, SpreadingWithThreadsIsTheSerialResultBitForBit) {
  const int n = 16;
  const std::size_t cells = static_cast<std::size_t>(n) * n * n;
  const auto x = random_points(2000, 21);
  const auto f = random_points(2000, 22, -1.0, 1.0);
  std::vector<double> sx(cells, 0.0), sy(cells, 0.0), sz(cells, 0.0);
  dem::spread_particle_forces(x, f, n, kTwoPi, 1.0, {sx.data(), sy.data(), sz.data()});
  for (const int threads : {2, 3}) {
    dem::ThreadPool pool(threads);
    std::vector<double> px(cells, 0.0), py(cells, 0.0), pz(cells, 0.0);
    dem::spread_particle_forces(x, f, n, kTwoPi, 1.0, {px.data(), py.data(), pz.data()}, &pool);
    EXPECT_TRUE(px == sx && py == sy && pz == sz) << threads << " threads";
  }
}

class TaylorGreenField : public ::testing::Test {
 protected:
  void SetUp() override {
    flow::GridOptions g;
    g.n = 32;
    solver = std::make_unique<flow::NavierStokesSolver>(g, flow::SolverParameters{0.01, 0.005});
    flow::set_taylor_green(*solver, v0);
  }
  // u = V0 (sin x cos y cos z, -cos x sin y cos z, 0)
  Vec3 velocity(const Vec3& x) const {
    return v0 * Vec3(std::sin(x[0]) * std::cos(x[1]) * std::cos(x[2]), -std::cos(x[0]) * std::sin(x[1]) * std::cos(x[2]), 0.0);
  }
  dem::Mat3 gradient(const Vec3& x) const {
    const double sx = std::sin(x[0]), cx = std::cos(x[0]), sy = std::sin(x[1]), cy = std::cos(x[1]);
    const double sz = std::sin(x[2]), cz = std::cos(x[2]);
    dem::Mat3 a;
    a << cx * cy * cz, -sx * sy * cz, -sx * cy * sz,  //
        sx * sy * cz, -cx * cy * cz, cx * sy * sz,    //
        0.0, 0.0, 0.0;
    return v0 * a;
  }
  double v0 = 0.7;
  std::unique_ptr<flow::NavierStokesSolver> solver;
};

TEST_F(TaylorGreenField, InterpolatedVelocityAndVorticityMatchTheAnalyticField) {
  dem::DnsFluidField field(32, kTwoPi, 4);
  field.update(*solver);
  const auto points = random_points(300, 3, -7.0, 14.0);
  double worst = 0.0;
  std::vector<flow::FlowSample> reference;
  std::vector<Eigen::Vector3d> wrapped;
  for (const Vec3& x : points) {
    const dem::FluidSample s = field.sample(x);
    worst = std::max(worst, (s.velocity - velocity(x)).norm());
    const dem::Mat3 a = gradient(x);
    const Vec3 omega(a(2, 1) - a(1, 2), a(0, 2) - a(2, 0), a(1, 0) - a(0, 1));
    EXPECT_LT((s.vorticity - omega).norm(), 2e-3 * v0);
    wrapped.push_back(x);
  }
  // Cubic Lagrange on dx = 2 pi / 32: error ~ (k dx)^4 / 24 ~ 6e-5 for k = 1.
  EXPECT_LT(worst, 1e-4 * v0);
  // The packed fast path computes the same interpolant as flow::PeriodicInterpolator.
  solver->sample(wrapped, reference, false, 4);
  std::vector<dem::FluidSample> batch;
  field.sample(points, batch);
  for (std::size_t p = 0; p < points.size(); ++p) {
    EXPECT_LT((batch[p].velocity - reference[p].velocity).norm(), 1e-13);
    EXPECT_LT((batch[p].vorticity - reference[p].vorticity).norm(), 1e-13);
  }
  // Six points per direction: O(dx^6).
  dem::DnsFluidField sixth(32, kTwoPi, 6);
  sixth.update(*solver);
  for (const Vec3& x : points) EXPECT_LT((sixth.sample(x).velocity - velocity(x)).norm(), 3e-6 * v0);
  EXPECT_THROW(dem::DnsFluidField(32, kTwoPi, 5), std::invalid_argument);
}

TEST_F(TaylorGreenField, LinearisationIsTheInterpolantAndItsSlope) {
  for (const int points : {4, 6}) {
    dem::DnsFluidField field(32, kTwoPi, points);
    field.update(*solver);
    ASSERT_TRUE(field.provides_linearisation());
    for (const Vec3& x : random_points(100, 21, -7.0, 14.0)) {
      const dem::FluidLinearisation lin = field.linearise(x);
      const dem::FluidSample s = field.sample(x);
      // The value is the interpolant at x (same stencil, same weights to round-off).
      EXPECT_LT((lin.at_origin.velocity - s.velocity).norm(), 1e-14) << points;
      EXPECT_LT((lin.at_origin.vorticity - s.vorticity).norm(), 1e-14) << points;
      // The slope is the interpolant's own derivative: central differences of sample() agree
      // to O(h^2) (the polynomial is smooth inside a cell; h keeps x and x +- h in one cell).
      const double h = 1e-6;
      for (int b = 0; b < 3; ++b) {
        Vec3 e = Vec3::Zero();
        e[b] = h;
        const dem::FluidSample plus = field.sample(x + e), minus = field.sample(x - e);
        const Vec3 du = (plus.velocity - minus.velocity) / (2 * h);
        const Vec3 dw = (plus.vorticity - minus.vorticity) / (2 * h);
        EXPECT_LT((lin.velocity_derivative.col(b) - du).norm(), 1e-7) << points;
        EXPECT_LT((lin.vorticity_derivative.col(b) - dw).norm(), 1e-7) << points;
      }
      // And it approximates the analytic gradient of the Taylor-Green field.
      EXPECT_LT((lin.velocity_derivative - gradient(x)).norm(), (points == 4 ? 2e-3 : 1e-4) * v0) << points;
      // First-order transport: at a displacement of 1.5e-3 (the path of a particle over one fluid
      // step at |v| = 0.3) the linearisation stays within (1/2) |d2u| d^2 of the interpolant.
      const Vec3 d(1.0e-3, -0.8e-3, 0.7e-3);
      EXPECT_LT((lin.at(d).velocity - field.sample(x + d).velocity).norm(), 0.5 * v0 * 3.0 * d.squaredNorm());
    }
  }
}

TEST_F(TaylorGreenField, LinearisedSamplingTracksEveryStepSampling) {
  // The same free particles over one fluid step (20 particle steps) with the flow interpolated at
  // every step and with the linearisation: the velocities differ by the neglected second-order
  // term only, well below the cubic interpolation error (1e-4 V0, test above).
  auto field = std::make_shared<dem::DnsFluidField>(32, kTwoPi, 4);
  field->update(*solver);
  auto run = [&](dem::FluidSampling sampling) {
    dem::SystemParameters p;
    p.box_length = kTwoPi;
    p.fluid_sampling = sampling;
    dem::System system(p);
    const auto x = random_points(200, 31);
    const auto v = random_points(200, 32, -0.3, 0.3);
    for (std::size_t i = 0; i < x.size(); ++i) system.add_particle(x[i], v[i], Vec3::Zero(), 0.01, 20.0);
    system.set_fluid_field(field);
    for (int k = 0; k < 20; ++k) system.advance();
    return system.particles();
  };
  const dem::Particles every = run(dem::FluidSampling::every_step);
  const dem::Particles linear = run(dem::FluidSampling::linearised);
  double worst_v = 0.0, worst_x = 0.0;
  for (std::size_t i = 0; i < every.size(); ++i) {
    worst_v = std::max(worst_v, (every.velocity[i] - linear.velocity[i]).norm());
    worst_x = std::max(worst_x, (every.position[i] - linear.position[i]).norm());
  }
  // Measured: 7.5e-9 and 9e-12. Non-zero: the linearised path was taken.
  EXPECT_GT(worst_v, 0.0);
  EXPECT_LT(worst_v, 5e-8);
  EXPECT_LT(worst_x, 1e-10);
  EXPECT_EQ(dem::parse_fluid_sampling("linearised"), dem::FluidSampling::linearised);
  EXPECT_EQ(dem::parse_fluid_sampling("every-step"), dem::FluidSampling::every_step);
  EXPECT_THROW(dem::parse_fluid_sampling("sometimes"), std::invalid_argument);
}

TEST_F(TaylorGreenField, SpectralPointValuesAreExact) {
  for (const Vec3& x : random_points(20, 5, -3.0, 9.0)) {
    const auto v = dem::evaluate_spectral(solver->grid(), solver->velocity_hat(), x);
    EXPECT_LT((v.velocity - velocity(x)).norm(), 1e-13);
    EXPECT_LT((v.velocity_gradient - gradient(x)).norm(), 1e-13);
  }
  // At grid nodes it equals the solver's own spectral gradient fields.
  solver->update_velocity_gradient();
  const double dx = solver->dx();
  for (int i : {0, 5, 17}) {
    const Vec3 x(i * dx, (i + 3) % 32 * dx, (2 * i) % 32 * dx);
    const auto v = dem::evaluate_spectral(solver->grid(), solver->velocity_hat(), x);
    const std::size_t idx = solver->grid().real_index(i, (i + 3) % 32, (2 * i) % 32);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(v.velocity_gradient(a, b), solver->velocity_gradient(a, b)[idx], 1e-13);
  }
}

TEST(NormalisedQ, VortexAndStrain) {
  dem::Mat3 rotation;
  rotation << 0, -1, 0, 1, 0, 0, 0, 0, 0;  // solid-body rotation at rate 1: |R|^2 = 2, S = 0
  EXPECT_NEAR(dem::normalised_q(rotation, 0.5), 0.25, 1e-15);
  dem::Mat3 strain;
  strain << 1, 0, 0, 0, -1, 0, 0, 0, 0;  // pure strain: |S|^2 = 2
  EXPECT_NEAR(dem::normalised_q(strain, 2.0), -4.0, 1e-15);
}
