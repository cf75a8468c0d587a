// A simulated run whose world goes non-finite while it runs (the object's velocity set to
// NaN through Bullet, as a blown-up contact would leave it) ends at once as a fault: the
// executive names the object's signals.csv column and the tick, and the run is aborted,
// never a success.
#include <BulletDynamics/Dynamics/btDiscreteDynamicsWorld.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "dexphase/sim/simulation.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::testing {
namespace {

// the first dynamic rigid body of the world: the scene's object
btRigidBody* object_body(sim::World& world) {
  btCollisionObjectArray& objects = world.bullet_world().getCollisionObjectArray();
  for (int i = 0; i < objects.size(); ++i) {
    btRigidBody* b = btRigidBody::upcast(objects[i]);
    if (b && b->getInvMass() > 0.0) return b;
  }
  return nullptr;
}

TEST(SimNonFinite, AnObjectThatTurnsNanEndsTheRunAsAFault) {
  control::LoadedScene scene = load_scene("grasp_cube.yaml");
  ASSERT_TRUE(scene.ok());
  sim::Simulation s(scene);
  for (int k = 0; k < 500; ++k) ASSERT_TRUE(s.step());
  ASSERT_FALSE(s.finished());
  btRigidBody* body = object_body(s.world());
  ASSERT_NE(body, nullptr);
  body->setLinearVelocity(btVector3(std::nan(""), 0.0, 0.0));
  body->activate(true);
  ASSERT_TRUE(s.step());  // tick 500, at t = 0.5 s
  EXPECT_TRUE(s.finished());
  EXPECT_EQ(s.outcome(), sim::Outcome::kAborted);
  const control::Executive& exec = s.executive();
  EXPECT_EQ(exec.status(), control::Executive::Status::kSafe);
  ASSERT_NE(exec.non_finite_column(), nullptr);
  EXPECT_STREQ(exec.non_finite_column(), "gt_object.object.x");
  EXPECT_EQ(exec.non_finite_t(), std::chrono::milliseconds(500));
  EXPECT_EQ(exec.fault(), "non-finite value: gt_object.object.x = nan at t = 0.500 s");
  EXPECT_FALSE(s.step()) << "the run ended";
}

}  // namespace
}  // namespace dexphase::testing
