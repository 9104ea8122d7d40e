// Quadrotor rigid bodies on ODE 0.16 (double): dBodyAddRelForce/Torque from the motor model, then
// dWorldStep (never QuickStep: its constraint reordering uses ODE's global RNG).
#include "mrnav/sim/quadrotor_dynamics.hpp"

#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <ode/ode.h>

#include "mrnav/sim/ode_library.hpp"

namespace mrnav::sim {
namespace {

Eigen::Matrix3d rotation_of(dBodyID body) {
  const dReal* r = dBodyGetRotation(body);  // 3 × 4, row major, 4th column padding
  Eigen::Matrix3d m;
  m << r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10];
  return m;
}

Eigen::Vector3d vector_of(const dReal* v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

}  // namespace

struct QuadrotorDynamics::Impl {
  struct Vehicle {
    dBodyID body;
    model::VehicleParams params;
    model::MotorModel motors;
    model::Wrench wrench;
  };

  OdeLibrary ode;  // first member: ODE is initialised before the world and closed after it
  dWorldID world = nullptr;
  double gravity_mps2 = 9.81;
  Eigen::Vector3d wind = Eigen::Vector3d::Zero();
  std::vector<Vehicle> vehicles;

  ~Impl() {
    for (Vehicle& v : vehicles) dBodyDestroy(v.body);
    if (world != nullptr) dWorldDestroy(world);
  }

  Vehicle& at(int i) {
    assert(i >= 0 && i < static_cast<int>(vehicles.size()));
    return vehicles[static_cast<std::size_t>(i)];
  }
  const Vehicle& at(int i) const {
    assert(i >= 0 && i < static_cast<int>(vehicles.size()));
    return vehicles[static_cast<std::size_t>(i)];
  }
};

QuadrotorDynamics::QuadrotorDynamics(const QuadrotorDynamicsParams& params)
    : impl_(std::make_unique<Impl>()) {
  if (!(std::isfinite(params.gravity_mps2) && params.gravity_mps2 >= 0.0)) {
    throw std::invalid_argument("QuadrotorDynamicsParams.gravity_mps2 = " +
                                std::to_string(params.gravity_mps2) + ": expected a finite value >= 0");
  }
  impl_->gravity_mps2 = params.gravity_mps2;
  impl_->world = dWorldCreate();
  if (impl_->world == nullptr) throw std::runtime_error("QuadrotorDynamics: dWorldCreate failed");
  dWorldSetGravity(impl_->world, 0.0, 0.0, -params.gravity_mps2);
  // Free bodies only: no sleeping, no artificial damping, ODE's (implicit) gyroscopic term on.
  dWorldSetAutoDisableFlag(impl_->world, 0);
  dWorldSetLinearDamping(impl_->world, 0.0);
  dWorldSetAngularDamping(impl_->world, 0.0);
}

QuadrotorDynamics::~QuadrotorDynamics() = default;
QuadrotorDynamics::QuadrotorDynamics(QuadrotorDynamics&&) noexcept = default;
QuadrotorDynamics& QuadrotorDynamics::operator=(QuadrotorDynamics&&) noexcept = default;

int QuadrotorDynamics::add(const model::VehicleParams& params, const Eigen::Vector3d& position_m,
                           double yaw_rad) {
  model::MotorModel motors(params);  // validates
  if (!position_m.allFinite() || !std::isfinite(yaw_rad)) {
    throw std::invalid_argument("QuadrotorDynamics::add: position and yaw must be finite");
  }
  dBodyID body = dBodyCreate(impl_->world);
  dMass mass;
  dMassSetZero(&mass);
  dMassSetParameters(&mass, params.mass_kg, 0.0, 0.0, 0.0, params.inertia_kgm2.x(),
                     params.inertia_kgm2.y(), params.inertia_kgm2.z(), 0.0, 0.0, 0.0);
  dBodySetMass(body, &mass);
  dBodySetPosition(body, position_m.x(), position_m.y(), position_m.z());
  const dQuaternion q = {std::cos(0.5 * yaw_rad), 0.0, 0.0, std::sin(0.5 * yaw_rad)};  // w, x, y, z
  dBodySetQuaternion(body, q);
  dBodySetLinearVel(body, 0.0, 0.0, 0.0);
  dBodySetAngularVel(body, 0.0, 0.0, 0.0);
  dBodySetGyroscopicMode(body, 1);
  dBodySetFiniteRotationMode(body, 0);
  impl_->vehicles.push_back(Impl::Vehicle{body, params, std::move(motors), model::Wrench{}});
  return static_cast<int>(impl_->vehicles.size()) - 1;
}

int QuadrotorDynamics::size() const { return static_cast<int>(impl_->vehicles.size()); }

void QuadrotorDynamics::set_rotor_commands(int i, const model::RotorArray& commands) {
  impl_->at(i).motors.set_commands(commands);
}

void QuadrotorDynamics::set_rotor_speeds(int i, const model::RotorArray& speeds) {
  impl_->at(i).motors.set_speeds(speeds);
}

void QuadrotorDynamics::set_state(int i, const model::QuadState& s) {
  const dBodyID body = impl_->at(i).body;
  const Eigen::Quaterniond q = s.q.normalized();
  dBodySetPosition(body, s.p.x(), s.p.y(), s.p.z());
  const dQuaternion dq = {q.w(), q.x(), q.y(), q.z()};
  dBodySetQuaternion(body, dq);
  dBodySetLinearVel(body, s.v.x(), s.v.y(), s.v.z());
  const Eigen::Vector3d w = q.toRotationMatrix() * s.omega;
  dBodySetAngularVel(body, w.x(), w.y(), w.z());
}

void QuadrotorDynamics::set_wind(const Eigen::Vector3d& wind) { impl_->wind = wind; }

void QuadrotorDynamics::step(double dt_s) {
  assert(dt_s > 0.0);
  for (Impl::Vehicle& v : impl_->vehicles) {
    const Eigen::Matrix3d r = rotation_of(v.body);
    const Eigen::Vector3d air_body =
        r.transpose() * (vector_of(dBodyGetLinearVel(v.body)) - impl_->wind);
    const Eigen::Vector3d omega_body = r.transpose() * vector_of(dBodyGetAngularVel(v.body));
    v.motors.update(dt_s);
    v.wrench = v.motors.wrench(air_body, omega_body);
    dBodyAddRelForce(v.body, v.wrench.force_N.x(), v.wrench.force_N.y(), v.wrench.force_N.z());
    dBodyAddRelTorque(v.body, v.wrench.torque_Nm.x(), v.wrench.torque_Nm.y(), v.wrench.torque_Nm.z());
  }
  dWorldStep(impl_->world, dt_s);
}

model::QuadState QuadrotorDynamics::state(int i) const {
  const dBodyID body = impl_->at(i).body;
  model::QuadState s;
  s.p = vector_of(dBodyGetPosition(body));
  const dReal* q = dBodyGetQuaternion(body);  // w, x, y, z
  s.q = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  s.v = vector_of(dBodyGetLinearVel(body));
  s.omega = rotation_of(body).transpose() * vector_of(dBodyGetAngularVel(body));
  return s;
}

const model::RotorArray& QuadrotorDynamics::rotor_speeds(int i) const {
  return impl_->at(i).motors.speeds();
}

const model::Wrench& QuadrotorDynamics::applied_wrench(int i) const { return impl_->at(i).wrench; }

const model::VehicleParams& QuadrotorDynamics::params(int i) const { return impl_->at(i).params; }

double QuadrotorDynamics::gravity_mps2() const { return impl_->gravity_mps2; }

}  // namespace mrnav::sim
