// One float64 Bullet dynamics world holding the aircraft and the ground.
// Bullet types stay inside this file's implementation; callers see NED
// vectors and quaternions.
#pragma once

#include <memory>

#include "tiltsitter/model/airframe.h"
#include "tiltsitter/model/state.h"

namespace tiltsitter {

struct ContactInfo {
  bool any = false;          // any body point touches the ground
  bool tail = false;         // a tail contact point touches the ground
  int points = 0;            // number of contact points
  double normal_force = 0;   // N, total normal force of the last step
};

struct WorldParams {
  double ground_friction = 0.8;  // -, ground friction (combined = ground * body)
  double body_friction = 0.8;    // -, wing / tail skid friction
  double restitution = 0.0;      // -
  bool ground = true;            // static ground plane at z_W = 0
  bool body_gyroscopic = true;   // Bullet's implicit gyroscopic term (Euler's equation)
};

class BulletWorld {
 public:
  BulletWorld(const Airframe& airframe, const WorldParams& params);
  ~BulletWorld();
  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;

  // Places the body (clears forces and contact caches).
  void SetState(const BodyState& s);
  // Applies the body wrench (N, N m in B) for the next step and advances by dt.
  void Step(const Wrench& wrench_B, double dt);
  BodyState state() const;
  ContactInfo contacts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tiltsitter
