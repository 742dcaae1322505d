#include "tiltsitter/sim/world.h"

#include <btBulletDynamicsCommon.h>

#include <vector>

namespace tiltsitter {

namespace {
// Bullet's default pools hold 4096 manifolds and 4096 collision algorithms and are
// zero-filled on construction (several ms per world: most of a Simulator::Reset).
// This world has one possible pair (wing-ground), so small pools suffice; an
// overflow would fall back to the heap, so the size never changes the physics.
btDefaultCollisionConstructionInfo SmallPools() {
  btDefaultCollisionConstructionInfo info;
  info.m_defaultMaxPersistentManifoldPoolSize = 8;
  info.m_defaultMaxCollisionAlgorithmPoolSize = 8;
  return info;
}
btVector3 Bt(const Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Vector3d Ei(const btVector3& v) { return Vector3d(v.x(), v.y(), v.z()); }
}  // namespace

struct BulletWorld::Impl {
  btDefaultCollisionConfiguration config{SmallPools()};
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  btConvexHullShape hull;
  // Ground: a large static slab whose top face is z_W = 0 (NED: z down). A
  // finite box, unlike btStaticPlaneShape, lets the broadphase skip the ground
  // entirely while the aircraft flies.
  btBoxShape plane{btVector3(1e4, 1e4, 1.0)};
  std::unique_ptr<btRigidBody> body;
  std::unique_ptr<btRigidBody> ground;
  btDefaultMotionState motion;
  double tail_z_threshold = 0;
  double last_dt = 1e-3;
};

BulletWorld::BulletWorld(const Airframe& a, const WorldParams& p) : impl_(std::make_unique<Impl>()) {
  auto& I = *impl_;
  I.world.setGravity(btVector3(0, 0, kGravity));
  // Two friction directions per contact point (Bullet's default solves one, along the
  // sliding direction, which lets a body lying on its contacts creep and turn under
  // loads below mu N, and breaks the left/right mirror symmetry on the ground).
  I.world.getSolverInfo().m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  // Wing planform (leading edge straight, tapered trailing edge) with its
  // thickness, plus two tail contact points at tail_from_cg.
  const auto& w = a.wing;
  const double t = 0.5 * w.thickness_ratio * w.root_chord;
  const double z_le = -a.mass.cg_from_le;
  const double half = 0.5 * w.span;
  const double hc = 0.5 * w.center_width;
  for (double sx : {-t, t}) {
    for (double sy : {-1.0, 1.0}) {
      I.hull.addPoint(btVector3(sx * 0.5, sy * half, z_le), false);
      I.hull.addPoint(btVector3(sx * 0.5, sy * half, z_le + w.tip_chord), false);
      I.hull.addPoint(btVector3(sx, sy * hc, z_le), false);
      I.hull.addPoint(btVector3(sx, sy * hc, z_le + w.root_chord), false);
      I.hull.addPoint(btVector3(sx * 0.5, sy * w.tail_skid_y, w.tail_from_cg), false);
    }
  }
  I.hull.recalcLocalAabb();
  I.hull.setMargin(w.collision_margin);
  I.tail_z_threshold = std::max(z_le + w.root_chord, w.tail_from_cg - 0.02);

  btRigidBody::btRigidBodyConstructionInfo info(a.mass.mass, &I.motion, &I.hull,
                                                btVector3(a.mass.ixx, a.mass.iyy, a.mass.izz));
  info.m_friction = p.body_friction;
  info.m_restitution = p.restitution;
  info.m_linearDamping = 0;
  info.m_angularDamping = 0;
  I.body = std::make_unique<btRigidBody>(info);
  I.body->setActivationState(DISABLE_DEACTIVATION);
  I.body->setSleepingThresholds(0, 0);
  // Bullet sets the implicit gyroscopic term by default: set or clear it explicitly, so that
  // body_gyroscopic = false really integrates w without the w x I w term.
  const int gyro = BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY;
  I.body->setFlags(p.body_gyroscopic ? (I.body->getFlags() | gyro) : (I.body->getFlags() & ~gyro));
  I.world.addRigidBody(I.body.get());

  if (p.ground) {
    I.plane.setMargin(0.0);
    btRigidBody::btRigidBodyConstructionInfo g(0, nullptr, &I.plane);
    g.m_startWorldTransform.setOrigin(btVector3(0, 0, 1.0));
    g.m_friction = p.ground_friction;
    g.m_restitution = p.restitution;
    I.ground = std::make_unique<btRigidBody>(g);
    I.world.addRigidBody(I.ground.get());
  }
}

BulletWorld::~BulletWorld() {
  auto& I = *impl_;
  if (I.ground) I.world.removeRigidBody(I.ground.get());
  I.world.removeRigidBody(I.body.get());
}

void BulletWorld::SetState(const BodyState& s) {
  auto& I = *impl_;
  btTransform tf;
  tf.setOrigin(Bt(s.p_W));
  tf.setRotation(btQuaternion(s.q_WB.x(), s.q_WB.y(), s.q_WB.z(), s.q_WB.w()));
  I.body->setCenterOfMassTransform(tf);
  I.motion.setWorldTransform(tf);
  I.body->setLinearVelocity(Bt(s.v_W));
  I.body->setAngularVelocity(Bt(s.q_WB * s.w_B));
  I.body->clearForces();
  I.world.getBroadphase()->getOverlappingPairCache()->cleanProxyFromPairs(I.body->getBroadphaseHandle(),
                                                                          &I.dispatcher);
  I.solver.reset();
}

void BulletWorld::Step(const Wrench& wb, double dt) {
  auto& I = *impl_;
  const btMatrix3x3& R = I.body->getCenterOfMassTransform().getBasis();
  I.body->applyCentralForce(R * Bt(wb.force_B));
  I.body->applyTorque(R * Bt(wb.torque_B));
  I.world.stepSimulation(dt, 0, dt);
  I.last_dt = dt;
}

BodyState BulletWorld::state() const {
  const auto& b = *impl_->body;
  const btTransform& tf = b.getCenterOfMassTransform();
  const btQuaternion q = tf.getRotation();
  BodyState s;
  s.p_W = Ei(tf.getOrigin());
  s.q_WB = Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
  s.v_W = Ei(b.getLinearVelocity());
  s.w_B = s.q_WB.conjugate() * Ei(b.getAngularVelocity());
  return s;
}

ContactInfo BulletWorld::contacts() const {
  const auto& I = *impl_;
  ContactInfo c;
  const int n = I.dispatcher.getNumManifolds();
  for (int m = 0; m < n; ++m) {
    const btPersistentManifold* pm = I.dispatcher.getManifoldByIndexInternal(m);
    const bool body0 = pm->getBody0() == I.body.get();
    for (int k = 0; k < pm->getNumContacts(); ++k) {
      const btManifoldPoint& pt = pm->getContactPoint(k);
      if (pt.getDistance() > 0.002) continue;
      c.any = true;
      ++c.points;
      c.normal_force += pt.getAppliedImpulse() / I.last_dt;
      const btVector3 local = body0 ? pt.m_localPointA : pt.m_localPointB;
      if (local.z() >= I.tail_z_threshold) c.tail = true;
    }
  }
  return c;
}

}  // namespace tiltsitter
