// The pick-and-place episodes the trained demo policy is collected, trained and evaluated on: which
// object goes to which placement (the task), where the objects stand, where the arm starts. The three
// evaluation conditions follow LIBERO-PRO: in-distribution, position perturbation (objects outside the
// training region) and task perturbation (object/placement pairs never seen together in training).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "pointact/pipeline/subgoal.h"
#include "pointact/rig/scene.h"

namespace pointact::rig {

struct Task {
  std::string object;     ///< a graspable body of make_tabletop_scene ("red cube")
  std::string placement;  ///< a region ("plate", "tray")
  /// "put the red cube on the plate" / "put the green box in the tray".
  std::string instruction() const;
};

enum class Condition : std::uint8_t { kInDistribution, kPositionPerturbation, kTaskPerturbation };
const char* to_string(Condition c);
/// "in_distribution", "position", "task"; false for anything else.
bool parse_condition(const std::string& s, Condition* out);

/// The tasks of the training set (each object and each placement appears), and the held-out pairs.
const std::vector<Task>& training_tasks();
const std::vector<Task>& held_out_tasks();

struct EpisodeSetup {
  Condition condition = Condition::kInDistribution;
  std::uint64_t seed = 0;
  Task task;
  std::vector<Eigen::Vector2d> object_offsets_m;  ///< per graspable body, in scene order, from the nominal layout
  Eigen::Vector3d start_p_m{0.45, 0.0, 0.30};     ///< TCP at the start (gripper open, pointing down)
};

/// Half-width of the training region: each object within ±kTrainingRegionM (x and y) of its nominal place.
inline constexpr double kTrainingRegionM = 0.06;

/// Training region: every object within ±6 cm of its nominal place (wide enough that remembering where a
/// task's object usually is does not grasp it). Position perturbation: all objects moved together by
/// 14–18 cm towards the robot and up to ±6 cm sideways, each with ±2 cm of its own (outside the region).
/// Objects stay 12 cm apart and off the placements (redrawn until they do). The arm starts within ±5 cm
/// (x), ±8 cm (y), ±4 cm (z) of (0.45, 0, 0.30). The task is drawn from the training tasks
/// (in-distribution, position) or the held-out ones (task). Deterministic for (condition, seed).
EpisodeSetup sample_episode(Condition condition, std::uint64_t seed);

/// The sub-goal rule the rig's pointactd runs with, and the collector switches sub-goals by (the rig's
/// gripper stops at the object's width, so "closed" is wider than pointactd's default).
pipeline::SubgoalConfig rig_subgoal_config();

/// The success radius R: the object's centre within this (xy) of the placement's centre.
inline constexpr double kSuccessRadiusM = 0.05;

/// Where the episode's object ended up, judged by the one success rule the collector, the evaluation and
/// the demo share: released (`carried` is not it), resting on the placement's top, within R of its centre.
struct PlacementCheck {
  bool placed = false;
  bool resting = false;  ///< released and resting on the placement's top
  double error_m = 0;    ///< object centre to placement centre, xy
};
PlacementCheck check_placement(const Scene& scene, int object_idx, int place_idx, int carried);

/// make_tabletop_scene with the setup's object offsets applied.
Scene make_episode_scene(const EpisodeSetup& setup);

}  // namespace pointact::rig
