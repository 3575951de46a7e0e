// The output envelope both sides of the action chunk enforce: each limit is hit by the chunk built to
// break it and no other, the rotation helpers round-trip, and bad limits are refused.
#include "pointact/safety/envelope.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "pointact/safety/rotation.h"

namespace pointact::safety {
namespace {

struct TestChunk {
  double p_ref[3] = {0.4, 0.0, 0.3};
  double w_ref[3] = {0.0, 0.0, 0.0};
  float actions[4 * 7] = {};
  int horizon = 4;
  double dt_s = 0.1;
  TestChunk() {
    // A slow, valid motion: 1 cm per step along x, gripper at 4 cm.
    for (int k = 0; k < horizon; ++k) {
      actions[k * 7 + 0] = 0.01f * static_cast<float>(k + 1);
      actions[k * 7 + 6] = 0.04f;
    }
  }
  ChunkView view() const {
    ChunkView v;
    v.reference_position_m = p_ref;
    v.reference_rotvec_rad = w_ref;
    v.horizon = horizon;
    v.action_dim = 7;
    v.dt_s = dt_s;
    v.actions = actions;
    return v;
  }
};

Violation check(const TestChunk& c, const Envelope& e = Envelope{}) {
  char detail[160];
  return check_chunk(e, c.view(), detail, sizeof detail);
}

TEST(Envelope, ASlowChunkInsideTheBoxPasses) { EXPECT_EQ(check(TestChunk{}), Violation::kNone); }

TEST(Envelope, EachLimitIsEnforcedWithItsOwnViolation) {
  struct Case {
    const char* name;
    void (*make_bad)(TestChunk*);
    Violation expected;
  };
  const Case cases[] = {
      {"NaN action", [](TestChunk* c) { c->actions[9] = std::numeric_limits<float>::quiet_NaN(); },
       Violation::kNonFinite},
      {"infinite action", [](TestChunk* c) { c->actions[2] = std::numeric_limits<float>::infinity(); },
       Violation::kNonFinite},
      {"NaN reference pose", [](TestChunk* c) { c->p_ref[1] = std::nan(""); }, Violation::kNonFinite},
      {"zero dt", [](TestChunk* c) { c->dt_s = 0; }, Violation::kNonFinite},
      {"target outside the box (x above 0.9 m)", [](TestChunk* c) { c->p_ref[0] = 0.89; },
       Violation::kOutsideWorkspace},
      {"target below the table (z < 0)",
       [](TestChunk* c) {
         c->p_ref[2] = 0.005;
         c->actions[3 * 7 + 2] = -0.01f;
       },
       Violation::kOutsideWorkspace},
      {"step of 6 cm (limit 5 cm)", [](TestChunk* c) { c->actions[2 * 7 + 0] = 0.08f; }, Violation::kStepLimit},
      {"4 cm per step at dt 50 ms (0.8 m/s, limit 0.5 m/s)",
       [](TestChunk* c) {
         c->dt_s = 0.05;
         for (int k = 0; k < 4; ++k) c->actions[k * 7] = 0.04f * static_cast<float>(k + 1);
       },
       Violation::kStepLimit},
      {"turn of 0.4 rad in one step", [](TestChunk* c) { c->actions[1 * 7 + 5] = 0.4f; }, Violation::kStepLimit},
      {"gripper above its range", [](TestChunk* c) { c->actions[3 * 7 + 6] = 0.09f; }, Violation::kGripperRange},
      {"negative gripper width", [](TestChunk* c) { c->actions[6] = -0.001f; }, Violation::kGripperRange},
  };
  for (const Case& k : cases) {
    TestChunk c;
    k.make_bad(&c);
    char detail[160] = {};
    EXPECT_EQ(check_chunk(Envelope{}, c.view(), detail, sizeof detail), k.expected) << k.name;
    EXPECT_NE(detail[0], '\0') << k.name;
  }
}

TEST(Envelope, StepTargetsComposeWithTheReferenceRotation) {
  // EE yawed 90°: a relative +x step is base +y, so a box that is narrow in y catches it and one narrow
  // in x does not.
  TestChunk c;
  c.w_ref[2] = M_PI / 2;
  Envelope narrow_y;
  narrow_y.workspace_min_m[1] = -0.02;
  narrow_y.workspace_max_m[1] = 0.02;
  EXPECT_EQ(check(c, narrow_y), Violation::kOutsideWorkspace);
  Envelope narrow_x;
  narrow_x.workspace_min_m[0] = 0.39;
  narrow_x.workspace_max_m[0] = 0.41;
  EXPECT_EQ(check(c, narrow_x), Violation::kNone);
}

TEST(Envelope, BadLimitsAreRefused) {
  EXPECT_TRUE(validate_envelope(Envelope{}).is_ok());
  Envelope e;
  e.workspace_min_m[2] = 1.0;  // above max
  EXPECT_FALSE(validate_envelope(e).is_ok());
  e = Envelope{};
  e.max_speed_mps = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(validate_envelope(e).is_ok());
  e = Envelope{};
  e.max_step_translation_m = 0;
  EXPECT_FALSE(validate_envelope(e).is_ok());
  e = Envelope{};
  e.gripper_min_m = e.gripper_max_m;
  EXPECT_FALSE(validate_envelope(e).is_ok());
  e = Envelope{};
  e.workspace_max_m[0] = std::nan("");
  const Status st = validate_envelope(e);
  EXPECT_FALSE(st.is_ok());
  EXPECT_NE(std::strstr(st.message(), "workspace x"), nullptr) << st.message();
}

TEST(Rotation, RotationVectorsRoundTripThroughQuaternions) {
  const double cases[][3] = {{0, 0, 0},           {1e-9, 0, 0},     {0.3, -0.2, 0.1},
                             {0, 0, M_PI - 1e-6}, {-2.0, 1.0, 0.5}, {0, 0, 4}};
  for (const auto& w : cases) {
    const Eigen::Vector3d back = rotvec_from_quaternion(quaternion_from_rotvec(w));
    // Angles above π come back as the equivalent shorter rotation.
    const Eigen::Matrix3d a = rotation_from_rotvec(w);
    const double wb[3] = {back.x(), back.y(), back.z()};
    EXPECT_LT((a - rotation_from_rotvec(wb)).norm(), 1e-9);
    EXPECT_LE(back.norm(), M_PI + 1e-9);
  }
  const double huge[3] = {1e200, 1e200, 0};  // its norm overflows a plain sum of squares, not stableNorm
  EXPECT_NEAR(quaternion_from_rotvec(huge).norm(), 1.0, 1e-12);
  const double inf_w[3] = {INFINITY, 0, 0};
  EXPECT_FALSE(quaternion_from_rotvec(inf_w).coeffs().allFinite());
  const double nan_w[3] = {std::nan(""), 0, 0};
  EXPECT_FALSE(quaternion_from_rotvec(nan_w).coeffs().allFinite());
  const double w[3] = {0, 0, 0.25};
  EXPECT_NEAR(angle_between(Eigen::Quaterniond::Identity(), quaternion_from_rotvec(w)), 0.25, 1e-12);
}

}  // namespace
}  // namespace pointact::safety
