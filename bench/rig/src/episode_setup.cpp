#include "pointact/rig/episode_setup.h"

#include <cmath>
#include <cstdio>
#include <random>

namespace pointact::rig {

std::string Task::instruction() const {
  return "put the " + object + (placement == "tray" ? " in the " : " on the ") + placement;
}

const char* to_string(Condition c) {
  switch (c) {
    case Condition::kInDistribution:
      return "in_distribution";
    case Condition::kPositionPerturbation:
      return "position";
    case Condition::kTaskPerturbation:
      return "task";
  }
  return "?";
}

bool parse_condition(const std::string& s, Condition* out) {
  for (Condition c : {Condition::kInDistribution, Condition::kPositionPerturbation, Condition::kTaskPerturbation}) {
    if (s == to_string(c)) {
      *out = c;
      return true;
    }
  }
  return false;
}

const std::vector<Task>& training_tasks() {
  static const std::vector<Task> kTasks = {{"red cube", "plate"}, {"green box", "tray"}, {"blue cylinder", "plate"}};
  return kTasks;
}

const std::vector<Task>& held_out_tasks() {
  static const std::vector<Task> kTasks = {{"red cube", "tray"}, {"green box", "plate"}, {"blue cylinder", "tray"}};
  return kTasks;
}

namespace {

// Objects stand apart (their grasps must not collide) and off the placement regions.
bool layout_ok(const Scene& nominal, const std::vector<Eigen::Vector2d>& offsets) {
  std::vector<Eigen::Vector2d> centres;
  std::size_t k = 0;
  for (const Body& b : nominal.bodies) {
    if (b.graspable) centres.push_back(b.T_base_body.translation().head<2>() + offsets[k++]);
  }
  for (std::size_t i = 0; i < centres.size(); ++i) {
    for (std::size_t j = i + 1; j < centres.size(); ++j) {
      if ((centres[i] - centres[j]).norm() < 0.12) return false;
    }
    for (const Body& r : nominal.bodies) {
      if (!r.region) continue;
      const double reach = 0.5 * r.size_m.head<2>().norm() + 0.05;
      if ((centres[i] - r.T_base_body.translation().head<2>()).norm() < reach) return false;
    }
  }
  return true;
}

}  // namespace

EpisodeSetup sample_episode(Condition condition, std::uint64_t seed) {
  // One stream per condition and seed: the same seed under two conditions gives unrelated episodes.
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(condition) * 0xD1B54A32D192ED03ull + 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  EpisodeSetup s;
  s.condition = condition;
  s.seed = seed;
  const std::vector<Task>& tasks = condition == Condition::kTaskPerturbation ? held_out_tasks() : training_tasks();
  s.task = tasks[static_cast<std::size_t>(rng() % tasks.size())];
  const Scene nominal = make_tabletop_scene();
  for (int attempt = 0;; ++attempt) {
    Eigen::Vector2d shift = Eigen::Vector2d::Zero();
    double jitter = kTrainingRegionM;
    if (condition == Condition::kPositionPerturbation) {
      // Draws in a fixed order (an argument list's is unspecified; this is the one GCC used when the
      // committed demonstrations were collected).
      const double sy = u(rng), sx = u(rng);
      shift = Eigen::Vector2d(-0.16 + 0.02 * sx, 0.06 * sy);
      jitter = 0.02;
    }
    s.object_offsets_m.clear();
    for (const Body& b : nominal.bodies) {
      if (!b.graspable) continue;
      const double oy = u(rng), ox = u(rng);
      s.object_offsets_m.push_back(shift + jitter * Eigen::Vector2d(ox, oy));
    }
    if (layout_ok(nominal, s.object_offsets_m)) break;
    if (attempt == 1000) {
      std::fprintf(stderr, "sample_episode: no layout with objects apart after 1000 draws (seed %llu)\n",
                   static_cast<unsigned long long>(seed));
      break;
    }
  }
  const double pz = u(rng), py = u(rng), px = u(rng);
  s.start_p_m = Eigen::Vector3d(0.45 + 0.05 * px, 0.08 * py, 0.30 + 0.04 * pz);
  return s;
}

pipeline::SubgoalConfig rig_subgoal_config() {
  pipeline::SubgoalConfig c;
  c.closed_width_m = 0.07;
  c.empty_width_m = 0.004;
  c.rise_m = 0.01;
  return c;
}

PlacementCheck check_placement(const Scene& scene, int object_idx, int place_idx, int carried) {
  const Body& o = scene.bodies[static_cast<std::size_t>(object_idx)];
  const Body& r = scene.bodies[static_cast<std::size_t>(place_idx)];
  const Eigen::Vector3d c = o.T_base_body.translation(), top = top_center(r);
  PlacementCheck p;
  p.resting = carried != object_idx && std::fabs(c.z() - o.size_m.z() / 2 - top.z()) < 2e-3;
  p.error_m = std::hypot(c.x() - top.x(), c.y() - top.y());
  p.placed = p.resting && p.error_m <= kSuccessRadiusM;
  return p;
}

Scene make_episode_scene(const EpisodeSetup& setup) {
  Scene scene = make_tabletop_scene();
  std::size_t k = 0;
  for (Body& b : scene.bodies) {
    if (!b.graspable || k >= setup.object_offsets_m.size()) continue;
    const Eigen::Vector2d& o = setup.object_offsets_m[k++];
    b.T_base_body.translation() += Eigen::Vector3d(o.x(), o.y(), 0);
  }
  return scene;
}

}  // namespace pointact::rig
