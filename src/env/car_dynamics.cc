#include "car_dynamics.h"

#include <algorithm>
#include <cmath>

namespace asyncrl::env::detail {

namespace {

// the hull outline, four convex pieces, in pixels (x kSize)
constexpr double kHullPoly1[4][2] = {{-60, 130}, {60, 130}, {60, 110}, {-60, 110}};
constexpr double kHullPoly2[4][2] = {{-15, 120}, {15, 120}, {20, 20}, {-20, 20}};
constexpr double kHullPoly3[8][2] = {{25, 20},   {50, -10},  {50, -40},  {20, -90},
                                     {-20, -90}, {-50, -40}, {-50, -10}, {-25, 20}};
constexpr double kHullPoly4[4][2] = {{-50, -120}, {50, -120}, {50, -90}, {-50, -90}};

b2Vec2 Vec(double x, double y) { return b2Vec2(static_cast<float>(x), static_cast<float>(y)); }

template <int N>
void AddHullFixture(b2Body* hull, const double (&poly)[N][2]) {
  b2Vec2 points[N];
  for (int i = 0; i < N; ++i) points[i] = Vec(poly[i][0] * Car::kSize, poly[i][1] * Car::kSize);
  b2PolygonShape shape;
  shape.Set(points, N);
  b2FixtureDef fd;  // default friction 0.2, category 1
  fd.shape = &shape;
  fd.density = 1.0f;
  hull->CreateFixture(&fd);
}

double Sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }  // np.sign

}  // namespace

Car::Car(b2World& world, double angle, double x, double y) {
  b2BodyDef hull_def;
  hull_def.type = b2_dynamicBody;
  hull_def.position = Vec(x, y);
  hull_def.angle = static_cast<float>(angle);
  hull_ = world.CreateBody(&hull_def);
  AddHullFixture(hull_, kHullPoly1);
  AddHullFixture(hull_, kHullPoly2);
  AddHullFixture(hull_, kHullPoly3);
  AddHullFixture(hull_, kHullPoly4);

  for (int i = 0; i < 4; ++i) {
    const double wx = kWheelPos[i][0], wy = kWheelPos[i][1];
    CarWheel& w = wheels_[static_cast<std::size_t>(i)];
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    // not rotated by the heading: Gymnasium's placement
    bd.position = Vec(x + wx * kSize, y + wy * kSize);
    bd.angle = static_cast<float>(angle);
    bd.userData.pointer = kWheelTag + static_cast<uintptr_t>(i);
    w.body = world.CreateBody(&bd);
    const b2Vec2 box[4] = {Vec(-kWheelW * kSize, kWheelR * kSize), Vec(kWheelW * kSize, kWheelR * kSize),
                           Vec(kWheelW * kSize, -kWheelR * kSize), Vec(-kWheelW * kSize, -kWheelR * kSize)};
    b2PolygonShape shape;
    shape.Set(box, 4);
    b2FixtureDef fd;
    fd.shape = &shape;
    fd.density = 0.1f;
    fd.restitution = 0.0f;
    fd.filter.categoryBits = 0x0020;
    fd.filter.maskBits = 0x001;
    w.body->CreateFixture(&fd);
    w.wheel_rad = kWheelR * kSize;

    b2RevoluteJointDef rjd;
    rjd.bodyA = hull_;
    rjd.bodyB = w.body;
    rjd.localAnchorA = Vec(wx * kSize, wy * kSize);
    rjd.localAnchorB.Set(0.0f, 0.0f);
    rjd.referenceAngle = 0.0f;  // pybox2d's implicit bodyB.angle - bodyA.angle
    rjd.enableMotor = true;
    rjd.enableLimit = true;
    rjd.maxMotorTorque = static_cast<float>(kMaxMotorTorque);
    rjd.motorSpeed = 0.0f;
    rjd.lowerAngle = -0.4f;
    rjd.upperAngle = 0.4f;
    w.joint = static_cast<b2RevoluteJoint*>(world.CreateJoint(&rjd));
  }
}

void Car::Gas(double gas) {
  gas = std::clamp(gas, 0.0, 1.0);
  for (std::size_t i = 2; i < 4; ++i) {
    CarWheel& w = wheels_[i];
    w.gas += std::min(gas - w.gas, 0.1);  // gradually up, at once down
  }
}

void Car::Brake(double brake) {
  for (CarWheel& w : wheels_) w.brake = brake;
}

void Car::Steer(double steer) {
  wheels_[0].steer = steer;
  wheels_[1].steer = steer;
}

void Car::Step(double dt) {
  for (CarWheel& w : wheels_) {
    // steering: the joint motor turns the wheel towards its target angle
    const double joint_angle = w.joint->GetJointAngle();
    const double dir = Sign(w.steer - joint_angle);
    const double val = std::abs(w.steer - joint_angle);
    w.joint->SetMotorSpeed(static_cast<float>(dir * std::min(50.0 * val, 3.0)));

    // grip: road where the wheel touches any tile (all tiles have road_friction 1), else grass
    const double friction_limit = w.tiles > 0 ? kFrictionLimit * 1.0 : kFrictionLimit * 0.6;

    const b2Vec2 forw = w.body->GetWorldVector(b2Vec2(0.0f, 1.0f));
    const b2Vec2 side = w.body->GetWorldVector(b2Vec2(1.0f, 0.0f));
    const b2Vec2 v = w.body->GetLinearVelocity();
    const double vf = static_cast<double>(forw.x) * v.x + static_cast<double>(forw.y) * v.y;  // forward speed
    const double vs = static_cast<double>(side.x) * v.x + static_cast<double>(side.y) * v.y;  // side speed

    // engine: the power spread over the wheel's speed, so torque falls as it spins up
    w.omega += dt * kEnginePower * w.gas / kWheelMomentOfInertia / (std::abs(w.omega) + 5.0);
    if (w.brake >= 0.9) {
      w.omega = 0.0;
    } else if (w.brake > 0.0) {
      const double dir_b = -Sign(w.omega);
      const double val_b = std::min(kBrakeForce * w.brake, std::abs(w.omega));  // low speed: stop
      w.omega += dir_b * val_b;
    }
    w.phase += w.omega * dt;

    // tyre: force along the slip between wheel surface and ground, capped by the grip
    const double vr = w.omega * w.wheel_rad;
    double f_force = (-vf + vr) * kTyreStiffness;
    double p_force = -vs * kTyreStiffness;
    const double force = std::sqrt(f_force * f_force + p_force * p_force);
    if (force > friction_limit) {
      f_force = f_force / force * friction_limit;
      p_force = p_force / force * friction_limit;
    }
    w.omega -= dt * f_force * w.wheel_rad / kWheelMomentOfInertia;
    w.body->ApplyForceToCenter(Vec(p_force * side.x + f_force * forw.x, p_force * side.y + f_force * forw.y), true);
  }
}

}  // namespace asyncrl::env::detail
