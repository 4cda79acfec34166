#pragma once
// The flat ODE state of one body, the vector the integrator steps, and its named slots.
#include <Eigen/Core>

namespace breakup::engine {

/// Offsets into BodyVector: position r_BF_F [m] (3), velocity v_BF_F [m/s] (3), attitude q_FB (4, wxyz),
/// inertial rate omega_BI_B [rad/s] (3), temperature [K], mass [kg], then the held contact wrench's work
/// since the step's start [J], integrated with the body (outside the error control) for the next resolve
/// to pay (CollisionBody::held).
namespace slot {
inline constexpr int position = 0;
inline constexpr int velocity = 3;
inline constexpr int attitude = 6;
inline constexpr int rate = 10;
inline constexpr int temperature = 13;
inline constexpr int mass = 14;
inline constexpr int held_work = 15;
}  // namespace slot

/// Slots under the error control (all but the held work).
inline constexpr int kControlledSlots = slot::held_work;
using BodyVector = Eigen::Matrix<double, slot::held_work + 1, 1>;

}  // namespace breakup::engine
