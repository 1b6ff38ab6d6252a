// The car of CarRacing (Gymnasium's car_dynamics.Car), not part of the public API: a hull
// of four polygons and four wheels on revolute joints, driven by a per-wheel model of
// engine, brake, steering motor and tyre friction applied as forces before each world
// step. Python's float64 arithmetic is kept (doubles), Box2D's state is float.
#pragma once

#include <box2d/box2d.h>

#include <array>
#include <cstdint>

namespace asyncrl::env::detail {

struct CarWheel {
  b2Body* body = nullptr;
  b2RevoluteJoint* joint = nullptr;
  double gas = 0.0, brake = 0.0, steer = 0.0;
  double phase = 0.0, omega = 0.0;  // rotation angle and speed, rad and rad/s
  double wheel_rad = 0.0;           // metres
  int tiles = 0;                    // road tiles touched (Gymnasium's w.tiles set, by count)
};

class Car {
 public:
  static constexpr double kSize = 0.02;
  static constexpr double kEnginePower = 100000000.0 * kSize * kSize;       // 40000
  static constexpr double kWheelMomentOfInertia = 4000.0 * kSize * kSize;   // 1.6
  static constexpr double kFrictionLimit = 1000000.0 * kSize * kSize;       // 400
  static constexpr double kWheelR = 27.0, kWheelW = 14.0;                   // pixels (x kSize)
  static constexpr double kBrakeForce = 15.0;                               // rad/s per unit brake
  static constexpr double kTyreStiffness = 205000.0 * kSize * kSize;        // 82
  static constexpr double kMaxMotorTorque = 180.0 * 900.0 * kSize * kSize;  // 64.8
  // wheel centres on the hull, front left, front right, rear left, rear right (x kSize)
  static constexpr double kWheelPos[4][2] = {{-55, 80}, {55, 80}, {-55, -82}, {55, -82}};
  // The body userData of wheel w is kWheelTag + w (tiles use other values; the hull 0).
  static constexpr uintptr_t kWheelTag = 0x10;

  // Creates the hull at (x, y) with heading `angle` (its +y axis points forward) and the
  // wheels at the unrotated offsets kWheelPos, as Gymnasium does; the joints pull them
  // into place during the first steps.
  Car(b2World& world, double angle, double x, double y);

  // Gymnasium's Car.gas/brake/steer: gas clipped to [0, 1], rising by at most 0.1 per call
  // on the rear wheels; brake and steer stored as given (brake on all wheels, steer on the
  // front ones).
  void Gas(double gas);
  void Brake(double brake);
  void Steer(double steer);
  // The forces of one time step of dt seconds (Car.step), applied before world.Step.
  void Step(double dt);

  b2Body* hull() const { return hull_; }
  const std::array<CarWheel, 4>& wheels() const { return wheels_; }
  std::array<CarWheel, 4>& wheels() { return wheels_; }

 private:
  b2Body* hull_ = nullptr;
  std::array<CarWheel, 4> wheels_;
};

}  // namespace asyncrl::env::detail
