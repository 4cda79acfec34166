// Sampler statistics with fixed seeds (reference/campaign.md §(c) T1-T4): moments within 4 standard errors,
// Kolmogorov-Smirnov distances below the alpha = 0.001 critical value D = 1.9495 / sqrt(n).
#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "samplers/samplers.hpp"

namespace breakup::samplers {
namespace {

constexpr std::uint64_t kSeed = 20121003;  // the study's re-entry date, any fixed value would do

/// Standard normal CDF written out here (oracle independent of the library).
double phi_cdf(double x) {
  return 0.5 * std::erfc(-x / std::numbers::sqrt2);
}
double phi_density(double x) {
  return std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi);
}

/// One-sample Kolmogorov-Smirnov distance sup |F_n - F| (sorts `values`).
double ks_distance(std::vector<double> values, const std::function<double(double)>& cdf) {
  std::sort(values.begin(), values.end());
  const double n = static_cast<double>(values.size());
  double distance = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double f = cdf(values[i]);
    distance = std::max({distance, static_cast<double>(i + 1) / n - f, f - static_cast<double>(i) / n});
  }
  return distance;
}

/// Two-sample Kolmogorov-Smirnov distance sup |F_a - F_b| by merging the sorted samples.
double ks_two_sample(std::vector<double> a, std::vector<double> b) {
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  std::size_t i = 0;
  std::size_t j = 0;
  double distance = 0.0;
  while (i < a.size() && j < b.size()) {
    const double x = std::min(a[i], b[j]);
    while (i < a.size() && a[i] <= x) ++i;
    while (j < b.size() && b[j] <= x) ++j;
    distance = std::max(distance, std::fabs(static_cast<double>(i) / static_cast<double>(a.size()) -
                                            static_cast<double>(j) / static_cast<double>(b.size())));
  }
  return distance;
}

double ks_critical_0001(std::size_t n) {
  return 1.9495 / std::sqrt(static_cast<double>(n));
}

/// Samples of one parameter over runs 0 .. n-1 of a Monte Carlo design.
std::vector<Sample> sample_parameter(const Distribution& distribution, std::uint64_t n,
                                     Design design = Design::monte_carlo) {
  const std::vector<Parameter> parameters{{"x", distribution}};
  EXPECT_EQ(validate(parameters, n, design), "");
  std::vector<Sample> samples;
  samples.reserve(n);
  for (std::uint64_t run = 0; run < n; ++run)
    samples.push_back(sample_run(kSeed, run, n, parameters, design)[0]);
  return samples;
}

struct Moments {
  double mean = 0.0;
  double sd = 0.0;
};
Moments moments(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  const double mean = sum / static_cast<double>(values.size());
  double squares = 0.0;
  for (const double v : values) squares += (v - mean) * (v - mean);
  return {mean, std::sqrt(squares / static_cast<double>(values.size() - 1))};
}

std::vector<double> component(const std::vector<Sample>& samples, std::size_t index, bool physical = true) {
  std::vector<double> values;
  values.reserve(samples.size());
  for (const Sample& s : samples) values.push_back(physical ? s.physical[index] : s.standard[index]);
  return values;
}

// T1: N = 10^4, mu = 80, sigma = 2: |mean - mu| < 4 * 0.02, |s - 2| < 4 * 0.01414, KS < 0.0195.
TEST(NormalSampler, MomentsAndKolmogorovSmirnov) {
  const auto samples = sample_parameter(Normal{.mean = 80.0, .sigma = 2.0}, 10'000);
  const std::vector<double> x = component(samples, 0);
  const Moments m = moments(x);
  EXPECT_NEAR(m.mean, 80.0, 0.08);
  EXPECT_NEAR(m.sd, 2.0, 0.0566);
  EXPECT_LT(ks_distance(x, [](double v) { return phi_cdf((v - 80.0) / 2.0); }), 0.0195);
  for (const Sample& s : samples) EXPECT_EQ(s.physical[0], 80.0 + 2.0 * s.standard[0]);  // standard = z
}

// T1 truncated: all samples inside, mean and sd against the truncated-normal formulas
// mean = mu + sigma (phi(a) - phi(b)) / Z, var = sigma^2 [1 + (a phi(a) - b phi(b)) / Z - ((phi(a) - phi(b))
// / Z)^2], Z = Phi(b) - Phi(a); KS against (Phi(z) - Phi(a)) / Z. Two intervals: straddling the mean and in
// the upper tail.
TEST(NormalSampler, TruncatedStaysInsideAndMatchesItsAnalyticLaw) {
  constexpr std::uint64_t kRuns = 10'000;
  struct Case {
    double low;
    double high;
  };
  const double mean = 73.0;
  const double sigma = 2.0;
  for (const Case c : {Case{70.0, 77.0}, Case{79.0, 81.0}}) {
    const double a = (c.low - mean) / sigma;
    const double b = (c.high - mean) / sigma;
    const double z_mass = phi_cdf(b) - phi_cdf(a);
    const double shift = (phi_density(a) - phi_density(b)) / z_mass;
    const double expected_mean = mean + sigma * shift;
    const double expected_sd =
        sigma * std::sqrt(1.0 + (a * phi_density(a) - b * phi_density(b)) / z_mass - shift * shift);
    const auto samples =
        sample_parameter(Normal{.mean = mean, .sigma = sigma, .low = c.low, .high = c.high}, kRuns);
    const std::vector<double> x = component(samples, 0);
    for (const double v : x) {
      ASSERT_GE(v, c.low);
      ASSERT_LE(v, c.high);
    }
    const Moments m = moments(x);
    EXPECT_NEAR(m.mean, expected_mean, 4.0 * expected_sd / std::sqrt(kRuns)) << c.low;
    EXPECT_LT(ks_distance(x, [&](double v) { return (phi_cdf((v - mean) / sigma) - phi_cdf(a)) / z_mass; }),
              ks_critical_0001(kRuns));
  }
  // The formulas themselves against mpmath (40 digits) for [3, 4] in standard units: mean 3.2604542855900212,
  // variance 0.049277793777393127, i.e. the second case above.
  const double shift = (phi_density(3.0) - phi_density(4.0)) / (phi_cdf(4.0) - phi_cdf(3.0));
  EXPECT_NEAR(shift, 3.2604542855900212, 1e-12);
}

// T2: U(0.8, 1.2), N = 10^5: mean 1 +- 4 * 3.65e-4; variance 0.4^2 / 12 = 0.0133333 +- 4 SE with
// SE = sqrt((mu4 - sigma^4) / N), mu4 = 0.4^4 / 80 (so 4 SE = 1.51e-4); min > 0.8, max < 1.2; KS < 0.00616.
TEST(UniformSampler, MomentsBoundsAndKolmogorovSmirnov) {
  constexpr std::uint64_t kRuns = 100'000;
  const std::vector<double> x = component(sample_parameter(Uniform{.low = 0.8, .high = 1.2}, kRuns), 0);
  const Moments m = moments(x);
  EXPECT_NEAR(m.mean, 1.0, 4.0 * 3.65e-4);
  const double variance = 0.4 * 0.4 / 12.0;
  const double mu4 = std::pow(0.4, 4) / 80.0;
  EXPECT_NEAR(m.sd * m.sd, variance, 4.0 * std::sqrt((mu4 - variance * variance) / kRuns));
  EXPECT_GT(*std::min_element(x.begin(), x.end()), 0.8);
  EXPECT_LT(*std::max_element(x.begin(), x.end()), 1.2);
  EXPECT_LT(ks_distance(x, [](double v) { return (v - 0.8) / 0.4; }), 0.00616);
}

/// Third row of the rotation matrix of q = (w, x, y, z): R e_z = (2(xz + wy), 2(yz - wx), 1 - 2(x^2 + y^2)).
double rotated_z_axis_z(const std::vector<double>& q) {
  return 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
}
double rotated_x_axis_x(const std::vector<double>& q) {
  return 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]);
}
double rotation_angle(double w) {
  return 2.0 * std::acos(std::min(1.0, std::fabs(w)));
}

// T3 (N = 10^5): unit norm, E[q] = 0, E[q q^T] = I/4, E|q_w| = 4/(3 pi), |q_w| CDF (2/pi)(c sqrt(1-c^2) +
// asin c), rotation angle CDF (theta - sin theta)/pi, E[theta] = pi/2 + 2/pi, rotated axes uniform on S^2.
TEST(HaarQuaternionSampler, MatchesTheHaarLawOnSO3) {
  constexpr std::uint64_t kRuns = 100'000;
  const auto samples = sample_parameter(HaarQuaternion{}, kRuns);
  std::vector<double> abs_w;
  std::vector<double> theta;
  std::vector<double> axis_z;
  std::vector<double> axis_x;
  Eigen::Vector4d mean = Eigen::Vector4d::Zero();
  Eigen::Matrix4d second = Eigen::Matrix4d::Zero();
  for (const Sample& s : samples) {
    ASSERT_EQ(s.physical.size(), 4u);
    ASSERT_EQ(s.standard.size(), 3u);
    const Eigen::Vector4d q(s.physical[0], s.physical[1], s.physical[2], s.physical[3]);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    mean += q;
    second += q * q.transpose();
    abs_w.push_back(std::fabs(q[0]));
    theta.push_back(rotation_angle(q[0]));
    axis_z.push_back(rotated_z_axis_z(s.physical));
    axis_x.push_back(rotated_x_axis_x(s.physical));
  }
  mean /= kRuns;
  second /= kRuns;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(mean[i], 0.0, 0.0063) << i;
    EXPECT_NEAR(second(i, i), 0.25, 4.0 * 0.00079) << i;
    for (int j = 0; j < i; ++j) EXPECT_NEAR(second(i, j), 0.0, 0.0026) << i << j;
  }
  EXPECT_NEAR(moments(abs_w).mean, 4.0 / (3.0 * std::numbers::pi), 0.0033);
  const double critical = 0.00616;  // alpha = 0.001, n = 10^5
  EXPECT_LT(ks_distance(abs_w,
                        [](double c) {
                          return 2.0 / std::numbers::pi * (c * std::sqrt(1.0 - c * c) + std::asin(c));
                        }),
            critical);
  EXPECT_LT(ks_distance(theta, [](double t) { return (t - std::sin(t)) / std::numbers::pi; }), critical);
  EXPECT_NEAR(moments(theta).mean, std::numbers::pi / 2.0 + 2.0 / std::numbers::pi,
              4.0 * 0.6458965 / std::sqrt(kRuns));
  EXPECT_LT(ks_distance(axis_z, [](double v) { return 0.5 * (v + 1.0); }), critical);
  EXPECT_LT(ks_distance(axis_x, [](double v) { return 0.5 * (v + 1.0); }), critical);
}

// T3 power check: the same KS test must reject uniform Euler 3-2-3 angles, whose R e_z z-component is
// cos(beta) with beta ~ U[0, 2 pi) (arcsine law; campaign.md observed D = 0.107).
TEST(HaarQuaternionSampler, KolmogorovSmirnovTestRejectsUniformEulerAngles) {
  constexpr std::uint64_t kRuns = 100'000;
  std::vector<double> axis_z;
  for (std::uint64_t run = 0; run < kRuns; ++run)
    axis_z.push_back(
        std::cos(2.0 * std::numbers::pi * Stream(kSeed, run, parameter_slot("euler")).uniform01(1)));
  EXPECT_GT(ks_distance(axis_z, [](double v) { return 0.5 * (v + 1.0); }), 0.05);
}

// T3 cross-check: Shoemake against normalised 4-vectors of iid N(0,1) (an independent construction of the
// Haar law): two-sample KS on theta and |q_w| below 1.9495 sqrt(2 / N).
TEST(HaarQuaternionSampler, AgreesWithNormalisedGaussianQuaternions) {
  constexpr std::uint64_t kRuns = 100'000;
  const auto samples = sample_parameter(HaarQuaternion{}, kRuns);
  std::vector<double> theta_shoemake;
  std::vector<double> theta_gauss;
  std::vector<double> w_shoemake;
  std::vector<double> w_gauss;
  for (std::uint64_t run = 0; run < kRuns; ++run) {
    const Stream stream(kSeed, run, parameter_slot("gaussian_quaternion"));
    Eigen::Vector4d g;
    for (int i = 0; i < 4; ++i) g[i] = inverse_normal_cdf(stream.uniform01(static_cast<std::uint64_t>(i)));
    g.normalize();
    theta_gauss.push_back(rotation_angle(g[0]));
    w_gauss.push_back(std::fabs(g[0]));
    theta_shoemake.push_back(rotation_angle(samples[run].physical[0]));
    w_shoemake.push_back(std::fabs(samples[run].physical[0]));
  }
  const double critical = 1.9495 * std::sqrt(2.0 / kRuns);
  EXPECT_LT(ks_two_sample(theta_shoemake, theta_gauss), critical);
  EXPECT_LT(ks_two_sample(w_shoemake, w_gauss), critical);
}

// T4 (N = 10^5, deg/s): omega ~ N((0, 10, 0), 9 I): means +- 4 * 0.00949, variances 9 +- 4 * 0.0402,
// covariances 0 +- 4 * 0.0285; Mahalanobis d^2 ~ chi^2_3 with CDF erf(sqrt(x/2)) - sqrt(2x/pi) e^(-x/2), KS <
// 0.00616.
TEST(MultivariateNormalSampler, StudyRotationRate) {
  constexpr std::uint64_t kRuns = 100'000;
  const Eigen::Vector3d mu(0.0, 10.0, 0.0);
  const auto samples = sample_parameter(MultivariateNormal{mu, 9.0 * Eigen::Matrix3d::Identity()}, kRuns);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Sample& s : samples) mean += Eigen::Vector3d(s.physical[0], s.physical[1], s.physical[2]);
  mean /= kRuns;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  std::vector<double> mahalanobis;
  for (const Sample& s : samples) {
    const Eigen::Vector3d d = Eigen::Vector3d(s.physical[0], s.physical[1], s.physical[2]) - mean;
    covariance += d * d.transpose();
    const Eigen::Vector3d from_mu = Eigen::Vector3d(s.physical[0], s.physical[1], s.physical[2]) - mu;
    mahalanobis.push_back(from_mu.squaredNorm() / 9.0);
  }
  covariance /= kRuns - 1;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(mean[i], mu[i], 4.0 * 0.00949) << i;
    EXPECT_NEAR(covariance(i, i), 9.0, 4.0 * 0.0402) << i;
    for (int j = 0; j < i; ++j) EXPECT_NEAR(covariance(i, j), 0.0, 4.0 * 0.0285) << i << j;
  }
  EXPECT_LT(ks_distance(mahalanobis,
                        [](double x) {
                          return std::erf(std::sqrt(x / 2.0)) -
                                 std::sqrt(2.0 * x / std::numbers::pi) * std::exp(-x / 2.0);
                        }),
            0.00616);
  EXPECT_NEAR(moments(mahalanobis).mean, 3.0, 4.0 * std::sqrt(6.0 / kRuns));
}

/// Cholesky-Banachiewicz, written out (slow obvious oracle for the library's Eigen LLT).
Eigen::Matrix3d cholesky_oracle(const Eigen::Matrix3d& a) {
  Eigen::Matrix3d l = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j <= i; ++j) {
      double sum = a(i, j);
      for (int k = 0; k < j; ++k) sum -= l(i, k) * l(j, k);
      l(i, j) = i == j ? std::sqrt(sum) : sum / l(j, j);
    }
  }
  return l;
}

// T4 non-diagonal Sigma: physical = mu + L z with the stored standard z (L from the oracle, L L^T = Sigma to
// 1e-14), and the sample covariance within 4 SE of Sigma, SE(s_ij) = sqrt((S_ii S_jj + S_ij^2) / N).
TEST(MultivariateNormalSampler, CorrelatedCovariance) {
  constexpr std::uint64_t kRuns = 100'000;
  const Eigen::Vector3d mu(1.0, -2.0, 0.5);
  Eigen::Matrix3d sigma;
  sigma << 4.0, 1.2, -0.6, 1.2, 9.0, 2.0, -0.6, 2.0, 1.0;
  const Eigen::Matrix3d l = cholesky_oracle(sigma);
  EXPECT_LT((l * l.transpose() - sigma).cwiseAbs().maxCoeff(), 1e-14);
  const auto samples = sample_parameter(MultivariateNormal{mu, sigma}, kRuns);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Sample& s : samples) {
    const Eigen::Vector3d x(s.physical[0], s.physical[1], s.physical[2]);
    const Eigen::Vector3d z(s.standard[0], s.standard[1], s.standard[2]);
    EXPECT_LT((x - (mu + l * z)).cwiseAbs().maxCoeff(), 1e-12);
    mean += x;
  }
  mean /= kRuns;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Sample& s : samples) {
    const Eigen::Vector3d d = Eigen::Vector3d(s.physical[0], s.physical[1], s.physical[2]) - mean;
    covariance += d * d.transpose();
  }
  covariance /= kRuns - 1;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(mean[i], mu[i], 4.0 * std::sqrt(sigma(i, i) / kRuns)) << i;
    for (int j = 0; j <= i; ++j) {
      const double se = std::sqrt((sigma(i, i) * sigma(j, j) + sigma(i, j) * sigma(i, j)) / kRuns);
      EXPECT_NEAR(covariance(i, j), sigma(i, j), 4.0 * se) << i << j;
    }
  }
}

// Choice with weights (1, 0, 3): frequencies 1/4, 0, 3/4 within 4 sqrt(p (1 - p) / N); a zero weight never
// wins.
TEST(ChoiceSampler, FrequenciesFollowTheWeights) {
  constexpr std::uint64_t kRuns = 100'000;
  const auto samples =
      sample_parameter(Choice{.values = {10.0, 20.0, 30.0}, .weights = {1.0, 0.0, 3.0}}, kRuns);
  double tens = 0.0;
  double thirties = 0.0;
  for (const Sample& s : samples) {
    ASSERT_NE(s.physical[0], 20.0);
    tens += s.physical[0] == 10.0 ? 1.0 : 0.0;
    thirties += s.physical[0] == 30.0 ? 1.0 : 0.0;
    EXPECT_EQ(s.physical[0], s.standard[0] < 0.25 ? 10.0 : 30.0);  // cumulative weights 1/4, 1/4, 1
  }
  const double tolerance = 4.0 * std::sqrt(0.25 * 0.75 / kRuns);
  EXPECT_NEAR(tens / kRuns, 0.25, tolerance);
  EXPECT_NEAR(thirties / kRuns, 0.75, tolerance);
}

TEST(Distribution, DimensionsAndValueWidths) {
  const MultivariateNormal mvn{Eigen::VectorXd::Zero(5), Eigen::MatrixXd::Identity(5, 5)};
  EXPECT_EQ(dimension(Normal{}), 1);
  EXPECT_EQ(dimension(Uniform{}), 1);
  EXPECT_EQ(dimension(HaarQuaternion{}), 3);
  EXPECT_EQ(dimension(mvn), 5);
  EXPECT_EQ(dimension(Choice{{1.0}, {1.0}}), 1);
  EXPECT_EQ(value_width(Normal{}), 1);
  EXPECT_EQ(value_width(Uniform{}), 1);
  EXPECT_EQ(value_width(HaarQuaternion{}), 4);
  EXPECT_EQ(value_width(mvn), 5);
  EXPECT_EQ(value_width(Choice{{1.0}, {1.0}}), 1);
}

// Bad parameters are reported (issue 5 §8), never thrown; each message names the offending field.
TEST(Distribution, ValidateReportsBadParameters) {
  auto mentions = [](const Distribution& d, const std::string& word) {
    const std::string message = validate(d);
    return message.find(word) != std::string::npos
               ? testing::AssertionSuccess()
               : testing::AssertionFailure() << "message: '" << message << "'";
  };
  EXPECT_EQ(validate(Normal{.mean = 73.0, .sigma = 2.0}), "");
  EXPECT_TRUE(mentions(Normal{.mean = 73.0, .sigma = 0.0}, "sigma"));
  EXPECT_TRUE(mentions(Normal{.mean = 73.0, .sigma = -1.0}, "sigma"));
  EXPECT_TRUE(mentions(Normal{.mean = NAN, .sigma = 1.0}, "mean"));
  EXPECT_TRUE(mentions(Normal{.mean = 0.0, .sigma = 1.0, .low = 2.0, .high = 1.0}, "low"));
  EXPECT_TRUE(mentions(Normal{.mean = 0.0, .sigma = 1.0, .low = 50.0}, "zero probability"));
  EXPECT_EQ(validate(Normal{.mean = 0.0, .sigma = 1.0, .low = 30.0}),
            "");  // Q(30) = 4.9e-198 is still usable
  EXPECT_TRUE(mentions(Uniform{.low = 1.2, .high = 0.8}, "low"));
  EXPECT_TRUE(mentions(Uniform{.low = 0.0, .high = INFINITY}, "finite"));
  Eigen::Matrix3d not_positive;
  not_positive << 1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0;  // eigenvalues 3, -1, 1
  EXPECT_TRUE(mentions(MultivariateNormal{Eigen::Vector3d::Zero(), not_positive}, "positive definite"));
  Eigen::Matrix3d asymmetric = Eigen::Matrix3d::Identity();
  asymmetric(0, 1) = 0.5;
  EXPECT_TRUE(mentions(MultivariateNormal{Eigen::Vector3d::Zero(), asymmetric}, "symmetric"));
  EXPECT_TRUE(mentions(MultivariateNormal{Eigen::Vector3d::Zero(), Eigen::Matrix2d::Identity()}, "3 x 3"));
  EXPECT_TRUE(mentions(MultivariateNormal{Eigen::VectorXd(0), Eigen::MatrixXd(0, 0)}, "at least one"));
  EXPECT_TRUE(mentions(Choice{{1.0, 2.0}, {1.0}}, "as many"));
  EXPECT_TRUE(mentions(Choice{{1.0, 2.0}, {1.0, -1.0}}, ">= 0"));
  EXPECT_TRUE(mentions(Choice{{1.0, 2.0}, {0.0, 0.0}}, "positive sum"));
  EXPECT_TRUE(mentions(Choice{{}, {}}, "empty"));
}

}  // namespace
}  // namespace breakup::samplers
