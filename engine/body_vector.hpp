#pragma once
// The flat ODE state of one body, the vector the integrator steps, and its named slots.
#include <Eigen/Core>

namespace breakup::engine {

/// Offsets into BodyVector: position r_BF_F [m] (3), velocity v_BF_F [m/s] (3), attitude q_FB (4, wxyz),
/// inertial rate omega_BI_B [rad/s] (3), temperature [K], mass [kg]; then, integrated with the body outside
/// the error control and zero at each step's start: the held contact wrench's work in the collision world's
/// frame [J], for the next resolve to pay (CollisionBody::held), the energy budget's works [J]
/// (EnergyBudget) and the momentum budget's angular impulses [N m s], inertial axes (AngularMomentumBudget).
namespace slot {
inline constexpr int position = 0;
inline constexpr int velocity = 3;
inline constexpr int attitude = 6;
inline constexpr int rate = 10;
inline constexpr int temperature = 13;
inline constexpr int mass = 14;
inline constexpr int held_work = 15;
inline constexpr int work_aero_force = 16;
inline constexpr int work_gravity = 17;
inline constexpr int work_frame = 18;
inline constexpr int work_held_force = 19;
inline constexpr int mass_loss_translation = 20;
inline constexpr int work_aero_moment = 21;
inline constexpr int work_held_moment = 22;
inline constexpr int mass_loss_rotation = 23;
inline constexpr int impulse_aero_moment = 24;  // 3
inline constexpr int impulse_held_moment = 27;  // 3
inline constexpr int momentum_mass_loss = 30;   // 3
inline constexpr int count = 33;
}  // namespace slot

/// Slots under the error control (all but the held work).
inline constexpr int kControlledSlots = slot::held_work;
using BodyVector = Eigen::Matrix<double, slot::count, 1>;

}  // namespace breakup::engine
