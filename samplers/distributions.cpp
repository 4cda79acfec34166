// Standard-space transforms (normal CDF and its inverse by AS241, truncation, Shoemake quaternions, choice)
// and the distribution descriptions built on them.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>

#include <Eigen/Cholesky>

#include "samplers/samplers.hpp"

namespace breakup::samplers {
namespace {

/// c[0] + c[1] r + ... + c[7] r^7 by Horner's rule.
double polynomial7(const std::array<double, 8>& c, double r) {
  double value = c[7];
  for (int i = 6; i >= 0; --i) value = value * r + c[static_cast<std::size_t>(i)];
  return value;
}

// Coefficients of Wichura's PPND16 (Algorithm AS241, Applied Statistics 37(3) 1988): rational approximations
// for the central region |p - 1/2| <= 0.425 (A/B), the intermediate tail r = sqrt(-log min(p, 1 - p)) <= 5
// (C/D) and the far tail (E/F).
constexpr std::array<double, 8> kCentralNumerator{
    3.3871328727963666080e0,  1.3314166789178437745e+2, 1.9715909503065514427e+3, 1.3731693765509461125e+4,
    4.5921953931549871457e+4, 6.7265770927008700853e+4, 3.3430575583588128105e+4, 2.5090809287301226727e+3};
constexpr std::array<double, 8> kCentralDenominator{1.0,
                                                    4.2313330701600911252e+1,
                                                    6.8718700749205790830e+2,
                                                    5.3941960214247511077e+3,
                                                    2.1213794301586595867e+4,
                                                    3.9307895800092710610e+4,
                                                    2.8729085735721942674e+4,
                                                    5.2264952788528545610e+3};
constexpr std::array<double, 8> kIntermediateNumerator{1.42343711074968357734e0,  4.63033784615654529590e0,
                                                       5.76949722146069140550e0,  3.64784832476320460504e0,
                                                       1.27045825245236838258e0,  2.41780725177450611770e-1,
                                                       2.27238449892691845833e-2, 7.74545014278341407640e-4};
constexpr std::array<double, 8> kIntermediateDenominator{1.0,
                                                         2.05319162663775882187e0,
                                                         1.67638483018380384940e0,
                                                         6.89767334985100004550e-1,
                                                         1.48103976427480074590e-1,
                                                         1.51986665636164571966e-2,
                                                         5.47593808499534494600e-4,
                                                         1.05075007164441684324e-9};
constexpr std::array<double, 8> kTailNumerator{6.65790464350110377720e0,  5.46378491116411436990e0,
                                               1.78482653991729133580e0,  2.96560571828504891230e-1,
                                               2.65321895265761230930e-2, 1.24266094738807843860e-3,
                                               2.71155556874348757815e-5, 2.01033439929228813265e-7};
constexpr std::array<double, 8> kTailDenominator{1.0,
                                                 5.99832206555887937690e-1,
                                                 1.36929880922735805310e-1,
                                                 1.48753612908506148525e-2,
                                                 7.86869131145613259100e-4,
                                                 1.84631831751005468180e-5,
                                                 1.42151175831644588870e-7,
                                                 2.04426310338993978564e-15};

/// N(0,1) probability of [low_z, high_z] for low_z <= 0: on the lower side Phi is accurate at both bounds; an
/// interval straddling 0 takes its mass from erf, which has no cancellation there.
double lower_side_mass(double low_z, double high_z) {
  if (high_z <= 0.0) return normal_cdf(high_z) - normal_cdf(low_z);
  return 0.5 * (std::erf(high_z / std::numbers::sqrt2) + std::erf(-low_z / std::numbers::sqrt2));
}

/// N(0,1) probability of [low_z, high_z], reflected onto the lower side.
double truncation_mass(double low_z, double high_z) {
  return low_z > 0.0 ? lower_side_mass(-high_z, -low_z) : lower_side_mass(low_z, high_z);
}

/// Truncated N(0,1) on [low_z, high_z] with low_z <= 0, where Phi(low_z) <= 1/2 carries no cancellation.
/// The target probability is taken from whichever tail keeps it <= 1/2, so Phi^-1 never sees one rounded
/// to 1.
double truncated_from_lower_side(double u, double low_z, double high_z) {
  const double mass = lower_side_mass(low_z, high_z);
  const double p = normal_cdf(low_z) + u * mass;
  if (p <= 0.5) return inverse_normal_cdf(p);
  const double q = normal_cdf(-high_z) + (1.0 - u) * mass;
  return -inverse_normal_cdf(q);
}

}  // namespace

double normal_cdf(double x) {
  return 0.5 * std::erfc(-x / std::numbers::sqrt2);
}

double inverse_normal_cdf(double p) {
  if (std::isnan(p)) return p;
  if (p <= 0.0) return -std::numeric_limits<double>::infinity();
  if (p >= 1.0) return std::numeric_limits<double>::infinity();
  const double q = p - 0.5;
  if (std::fabs(q) <= 0.425) {
    const double r = 0.180625 - q * q;
    return q * polynomial7(kCentralNumerator, r) / polynomial7(kCentralDenominator, r);
  }
  double r = std::sqrt(-std::log(q < 0.0 ? p : 1.0 - p));
  double magnitude = 0.0;
  if (r <= 5.0) {
    r -= 1.6;
    magnitude = polynomial7(kIntermediateNumerator, r) / polynomial7(kIntermediateDenominator, r);
  } else {
    r -= 5.0;
    magnitude = polynomial7(kTailNumerator, r) / polynomial7(kTailDenominator, r);
  }
  return q < 0.0 ? -magnitude : magnitude;
}

double truncated_standard_normal(double u, double low_z, double high_z) {
  // Reflection z -> -z, u -> 1 - u (exact for the stream's uniforms) keeps the work on the lower side.
  const double z = low_z > 0.0 ? -truncated_from_lower_side(1.0 - u, -high_z, -low_z)
                               : truncated_from_lower_side(u, low_z, high_z);
  // Rounding guard: Phi^-1(Phi(bound)) may differ from the bound by a few ulps; this moves no sample further.
  return std::clamp(z, low_z, high_z);
}

double normal(double mean, double sigma, double u) {
  return mean + sigma * inverse_normal_cdf(u);
}

double uniform(double low, double high, double u) {
  return low + (high - low) * u;
}

std::array<double, 4> haar_quaternion_wxyz(double u1, double u2, double u3) {
  const double r1 = std::sqrt(1.0 - u1);
  const double r2 = std::sqrt(u1);
  const double theta1 = 2.0 * std::numbers::pi * u2;
  const double theta2 = 2.0 * std::numbers::pi * u3;
  return {r2 * std::cos(theta2), r1 * std::sin(theta1), r1 * std::cos(theta1), r2 * std::sin(theta2)};
}

std::size_t choice_index(std::span<const double> weights, double u) {
  double total = 0.0;
  for (const double weight : weights) total += weight;
  const double target = u * total;
  double cumulative = 0.0;
  std::size_t last_positive = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (weights[i] <= 0.0) continue;
    cumulative += weights[i];
    last_positive = i;
    if (target < cumulative) return i;
  }
  return last_positive;  // u close to 1 with a rounded-down cumulative sum
}

int dimension(const Distribution& distribution) {
  return std::visit(
      [](const auto& d) -> int {
        using D = std::decay_t<decltype(d)>;
        if constexpr (std::is_same_v<D, HaarQuaternion>)
          return 3;
        else if constexpr (std::is_same_v<D, MultivariateNormal>)
          return static_cast<int>(d.mean.size());
        else
          return 1;
      },
      distribution);
}

int value_width(const Distribution& distribution) {
  return std::holds_alternative<HaarQuaternion>(distribution) ? 4 : dimension(distribution);
}

namespace {

// Smallest truncation probability accepted: the smallest uniform (2^-53) times it stays a normal double, so
// the inverse-CDF target never underflows to 0.
constexpr double kSmallestTruncationMass = 1e-290;

// Relative asymmetry |S_ij - S_ji| / max_k |S_kk| accepted in a covariance (rounding in a file, not a typo).
constexpr double kCovarianceSymmetryTolerance = 1e-12;

std::string validate_normal(const Normal& normal) {
  if (!std::isfinite(normal.mean)) return "normal: mean must be finite";
  if (!std::isfinite(normal.sigma) || !(normal.sigma > 0.0)) return "normal: sigma must be finite and > 0";
  if (normal.low && !std::isfinite(*normal.low)) return "normal: low must be finite";
  if (normal.high && !std::isfinite(*normal.high)) return "normal: high must be finite";
  if (normal.low && normal.high && !(*normal.low < *normal.high)) return "normal: low must be < high";
  const double low_z =
      normal.low ? (*normal.low - normal.mean) / normal.sigma : -std::numeric_limits<double>::infinity();
  const double high_z =
      normal.high ? (*normal.high - normal.mean) / normal.sigma : std::numeric_limits<double>::infinity();
  if (!(truncation_mass(low_z, high_z) >= kSmallestTruncationMass))
    return "normal: the truncation interval [low, high] has (numerically) zero probability";
  return {};
}

std::string validate_uniform(const Uniform& uniform) {
  if (!std::isfinite(uniform.low) || !std::isfinite(uniform.high))
    return "uniform: low and high must be finite";
  if (!(uniform.low < uniform.high)) return "uniform: low must be < high";
  if (!std::isfinite(uniform.high - uniform.low)) return "uniform: high - low overflows";
  return {};
}

std::string validate_multivariate_normal(const MultivariateNormal& mvn) {
  const Eigen::Index n = mvn.mean.size();
  if (n < 1) return "multivariate_normal: mean must have at least one entry";
  if (!mvn.mean.allFinite()) return "multivariate_normal: mean must be finite";
  if (mvn.covariance.rows() != n || mvn.covariance.cols() != n)
    return "multivariate_normal: covariance must be " + std::to_string(n) + " x " + std::to_string(n) +
           " (the size of mean)";
  if (!mvn.covariance.allFinite()) return "multivariate_normal: covariance must be finite";
  const double scale = mvn.covariance.diagonal().cwiseAbs().maxCoeff();
  if ((mvn.covariance - mvn.covariance.transpose()).cwiseAbs().maxCoeff() >
      kCovarianceSymmetryTolerance * scale)
    return "multivariate_normal: covariance must be symmetric";
  if (Eigen::LLT<Eigen::MatrixXd>(mvn.covariance).info() != Eigen::Success)
    return "multivariate_normal: covariance is not positive definite (Cholesky factorisation failed)";
  return {};
}

std::string validate_choice(const Choice& choice) {
  if (choice.values.empty()) return "choice: values must not be empty";
  if (choice.weights.size() != choice.values.size())
    return "choice: weights must have as many entries as values (" + std::to_string(choice.values.size()) +
           ")";
  double total = 0.0;
  for (std::size_t i = 0; i < choice.values.size(); ++i) {
    if (!std::isfinite(choice.values[i])) return "choice: values must be finite";
    if (!std::isfinite(choice.weights[i]) || choice.weights[i] < 0.0)
      return "choice: weights must be finite and >= 0";
    total += choice.weights[i];
  }
  if (!(total > 0.0) || !std::isfinite(total)) return "choice: weights must have a finite positive sum";
  return {};
}

}  // namespace

std::string validate(const Distribution& distribution) {
  return std::visit(
      [](const auto& d) -> std::string {
        using D = std::decay_t<decltype(d)>;
        if constexpr (std::is_same_v<D, Normal>)
          return validate_normal(d);
        else if constexpr (std::is_same_v<D, Uniform>)
          return validate_uniform(d);
        else if constexpr (std::is_same_v<D, MultivariateNormal>)
          return validate_multivariate_normal(d);
        else if constexpr (std::is_same_v<D, Choice>)
          return validate_choice(d);
        else
          return {};
      },
      distribution);
}

}  // namespace breakup::samplers
