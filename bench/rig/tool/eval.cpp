// pointact-rig eval: closed-loop evaluation of trained policies through the real pointactd on loopback
// DDS. Each checkpoint is converted by pointact-convert (int8 device model); pointactd runs it in
// lockstep (control.mode: lockstep, simulated time advanced per tick), with the rig's camera, oracle VLM
// (through pointact-vlm), backbone and arm: the arm executes the published chunks through the arm-side
// executor (runtime/arm) and nothing else moves it. Conditions as LIBERO-PRO defines them; success
// rates with 95 % Wilson intervals. Writes OUT/table.md, table.json, chart.png, contact_sheet.png.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "demo_types.h"
#include "pointact/arm/executor.h"
#include "pointact/core/cli.h"
#include "pointact/core/clock.h"
#include "pointact/core/file_io.h"
#include "pointact/core/json_writer.h"
#include "pointact/rig/backbone_sim.h"
#include "pointact/rig/episode_setup.h"
#include "pointactd_process.h"
#include "rig_session.h"
#include "rig_tool.h"

namespace pointact::rig {

namespace {

constexpr std::int64_t kTickNs = 100'000'000;   // 10 Hz, the rig's pointactd rate
constexpr std::int64_t kArmStepNs = 2'000'000;  // the executor at 500 Hz
constexpr double kMaxEpisodeS = 25;             // T

struct Variant {
  std::string name, checkpoint, model;
};

struct Options {
  SessionOptions session;
  std::string convert;
  std::vector<Variant> variants;
  std::vector<Condition> conditions = {Condition::kInDistribution, Condition::kPositionPerturbation,
                                       Condition::kTaskPerturbation};
  int episodes = 50;
  std::uint64_t seed = 100000;  ///< evaluation seeds start here (training used 1..)
  int sheet_per_cell = 1;       ///< contact-sheet tiles per (variant, condition): one success, one failure
  double min_success = -1;      ///< --check: exit 1 if a variant's in-distribution rate is below
  int execute_steps = 4;        ///< the executor takes a new chunk every this many ticks (action chunking)
  bool verbose = false;         ///< one line per episode
  bool trace = false;           ///< OUT/VARIANT/trace.csv: every tick of every episode
};

struct Outcome {
  bool success = false;
  bool grounded = false;
  double time_s = 0, error_m = -1;
  int motion_chunks = 0, hold_chunks = 0;
  std::string why;
  EpisodeResult sheet;  ///< for the contact sheet
};

struct Cell {
  std::string variant;
  Condition condition;
  int n = 0, successes = 0;
  double lo = 0, hi = 0;
  std::vector<Outcome> outcomes;
};

/// 95 % Wilson score interval of k successes in n trials.
void wilson(int k, int n, double* lo, double* hi) {
  if (n == 0) {
    *lo = 0, *hi = 1;
    return;
  }
  const double z = 1.959963984540054, p = static_cast<double>(k) / n;
  const double d = 1 + z * z / n, c = p + z * z / (2.0 * n);
  const double r = z * std::sqrt(p * (1 - p) / n + z * z / (4.0 * n * n));
  *lo = std::max(0.0, (c - r) / d);
  *hi = std::min(1.0, (c + r) / d);
}

class Eval {
 public:
  explicit Eval(Options o) : opt_(std::move(o)) {}
  int run();

 private:
  bool run_variant(const Variant& v, int index, std::vector<Cell>* cells);
  bool run_episode(RigSession* s, dds::Writer<msgs::SimTick>* ticks, const EpisodeSetup& setup, std::uint64_t id,
                   Outcome* out, std::string* error);
  Options opt_;
  std::FILE* trace_ = nullptr;
  std::int64_t sim_ns_ = 0;  ///< the simulated clock (realtime-like epoch ns), advanced per tick
  std::uint64_t tick_seq_ = 0;
};

bool Eval::run_episode(RigSession* s, dds::Writer<msgs::SimTick>* ticks, const EpisodeSetup& setup, std::uint64_t id,
                       Outcome* out, std::string* error) {
  Scene scene = make_episode_scene(setup);
  const int obj = scene.find(setup.task.object), place = scene.find(setup.task.placement);
  const std::string instruction = setup.task.instruction();
  ArmSim arm(ArmConfig{}, setup.start_p_m);
  arm.set_mode(ArmMode::kFollowSetpoints);
  // A fresh executor per episode: the arm starts elsewhere, as after a reset on a real robot.
  arm::Executor ex;
  arm::ExecutorConfig ecfg = rig_executor_config();
  // Chunks are handed over every execute_steps ticks: the watchdog covers that interval and one tick more.
  ecfg.watchdog_ns = std::max(ecfg.watchdog_ns, (opt_.execute_steps + 1) * kTickNs);
  if (const Status st = arm::Executor::create(ecfg, &ex); !st.is_ok()) {
    *error = st.message();
    return false;
  }
  EpisodeSpec spec;
  spec.name = std::string(to_string(setup.condition)) + " #" + std::to_string(setup.seed);
  spec.instruction = instruction;
  spec.target = setup.task.object;
  spec.placement = setup.task.placement;
  spec.vlm.latency_s = 0;  // the oracle answers at once: simulated time stands still while it does
  out->sheet.spec = spec;
  out->sheet.scene_at_grounding = scene;

  sim_ns_ += 10'000'000'000LL;  // episodes 10 s apart in simulated time: nothing of the last one is fresh
  const std::int64_t t0 = sim_ns_;
  s->begin_episode(spec, obj, place);
  // The scene is in pointactd's camera input before the task is: pointactd's VLM image thread (5 Hz,
  // real time) sends only the newest frame, so an image of the last episode rarely reaches the bridge
  // after the instruction. Correctness does not rest on this wait: only groundings of this episode's
  // images count (source stamp >= t0) and pointactd waits for the one the rig saw; the wait saves the
  // 20 s timeout of a grounding pointactd would refuse.
  RgbdFrame frame;
  if (!s->renderer->render(scene, &frame, error)) return false;
  s->cam.publish(frame, scene.color, t0);
  s->remember_frame({t0, frame.mask, frame.rgb, scene});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  msgs::Instruction ins{};
  ins.stamp_ns = t0;
  ins.episode_id = id;
  ins.text_length = msgs::set_text(ins.text, sizeof ins.text, instruction.c_str());
  (void)s->peer.instruction.write(ins);
  struct EndOfEpisode {
    RigSession* s;
    ~EndOfEpisode() { s->end_episode(); }
  } end_of_episode{s};

  BackboneConfig bb;
  bb.width = opt_.session.vl_width;
  Eigen::Vector3d rendered_obj = scene.bodies[static_cast<std::size_t>(obj)].T_base_body.translation();
  msgs::ActionChunk chunk;
  const auto wall0 = std::chrono::steady_clock::now();
  const auto waited_too_long = [&](double limit_s) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() > limit_s;
  };
  int since_handed = 1 << 20;
  std::int64_t grounding_stamp_ns = 0;
  for (int k = 0;; ++k, ++since_handed) {
    const std::int64_t t = t0 + k * kTickNs;
    sim_ns_ = t;
    const Eigen::Vector3d obj_now = scene.bodies[static_cast<std::size_t>(obj)].T_base_body.translation();
    if ((obj_now - rendered_obj).norm() > 1e-9) {
      if (!s->renderer->render(scene, &frame, error)) return false;
      rendered_obj = obj_now;
    }
    // This tick's inputs, all stamped with its simulated time.
    s->cam.publish(frame, scene.color, t);
    s->remember_frame({t, frame.mask, frame.rgb, scene});
    msgs::RobotState st{};
    arm.fill_state(&st);
    st.stamp_ns = t;
    (void)s->peer.state.write(st);
    s->publish_backbone(bb, frame, instruction, id, t);
    // The first tick waits (in real time) for the VLM's grounding: simulated time stands still meanwhile.
    if (k == 0) {
      while (!out->grounded) {
        while (s->grounding_rd.take(s->grounding.get())) {
          // Only a grounding of this episode's images: one of the last episode's frame (pointactd's VLM
          // image thread can still hold it) is refused by pointactd and asked again.
          if (s->grounding->episode_id == id && s->grounding->num_points == 2 && s->grounding->source_stamp_ns >= t0) {
            out->grounded = true;
            grounding_stamp_ns = s->grounding->source_stamp_ns;
          }
        }
        if (out->grounded) break;
        if (waited_too_long(20)) {
          out->why = "no grounding from pointact-vlm within 20 s";
          return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        s->cam.publish(frame, scene.color, t);  // pointactd's VLM image thread sends the newest frame
      }
    }
    msgs::SimTick tick{};
    tick.stamp_ns = t;
    tick.seq = ++tick_seq_;
    tick.state_stamp_ns = t;
    tick.features_stamp_ns = t;
    tick.depth_stamp_ns = t;
    // The grounding the rig saw must be pointactd's too before the tick: the first motion never depends
    // on which process DDS delivered it to first (the runs repeat exactly).
    tick.grounding_source_stamp_ns = grounding_stamp_ns;
    (void)ticks->write(tick);
    // pointactd answers every lockstep tick with a chunk stamped with the tick's time.
    const auto asked = std::chrono::steady_clock::now();
    bool answered = false;
    while (!answered) {
      while (s->peer.chunk.take(&chunk)) {
        if (chunk.publish_stamp_ns != t) continue;
        answered = true;
        if (chunk.kind == static_cast<std::uint8_t>(msgs::ChunkKind::kMotion) && chunk.episode_id == id) {
          ++out->motion_chunks;
          // Action chunking, as GR00T deployments run it: a chunk's first steps are executed open loop
          // (--execute-steps), then the newest chunk takes over; a hold or an ended chunk hands over at once.
          if (since_handed >= opt_.execute_steps || ex.state() != arm::ExecState::kTracking) {
            if (ex.on_chunk(chunk, arm::TimePoint{t, t}) == arm::ExecEvent::kNone) since_handed = 0;
          }
        } else {
          ++out->hold_chunks;
          // A hold stops the arm at once, as pointact-arm does; the next motion chunk is taken as it comes.
          if (chunk.episode_id == id) {
            (void)ex.on_chunk(chunk, arm::TimePoint{t, t});
            since_handed = 1 << 20;
          }
        }
      }
      if (answered) break;
      int status = 0;
      if (s->pointactd.exited(&status)) {
        *error = "pointactd exited:\n" + read_log(opt_.session.out + "/pointactd.log");
        return false;
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count() > 10) {
        *error = "pointactd did not answer sim tick " + std::to_string(tick.seq) + " within 10 s";
        return false;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    while (s->grounding_rd.take(s->grounding.get())) {
    }
    // The arm until the next tick: the executor's setpoints at 500 Hz, nothing else moves it.
    for (std::int64_t a = t + kArmStepNs; a <= t + kTickNs; a += kArmStepNs) {
      msgs::RobotState m{};
      arm.fill_state(&m);
      (void)ex.set_measured(m.tcp_position_m, m.tcp_rotvec_rad, m.finger_width_m[0] + m.finger_width_m[1]);
      arm::Setpoint sp;
      if (ex.next(arm::TimePoint{a, a}, &sp)) arm.command(sp);
      arm.step(static_cast<double>(a - t0) / 1e9, static_cast<double>(kArmStepNs) / 1e9, &scene);
    }
    const double ts = static_cast<double>(t + kTickNs - t0) / 1e9;
    out->sheet.tcp_path.push_back(arm.position());
    if (trace_ != nullptr) {
      const Eigen::Vector3d& p = arm.position();
      std::fprintf(trace_, "%llu,%.1f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%s\n", static_cast<unsigned long long>(id), ts,
                   p.x(), p.y(), p.z(), arm.width(), arm.carried() == obj ? 1 : 0, static_cast<int>(chunk.subgoal),
                   static_cast<int>(chunk.kind), arm::exec_state_name(ex.state()));
    }
    const PlacementCheck pc = check_placement(scene, obj, place, arm.carried());
    out->error_m = pc.error_m;
    if (pc.placed) {
      out->success = true;
      out->time_s = ts;
      break;
    }
    if (ts >= kMaxEpisodeS) {
      out->time_s = ts;
      const Body& o = scene.bodies[static_cast<std::size_t>(obj)];
      const bool on_table = std::fabs(o.T_base_body.translation().z() - o.size_m.z() / 2) < 2e-3;
      out->why = arm.carried() == obj ? "still holding the object at T"
                                      : (on_table && out->error_m > 0.02 ? "the object is on the table" : "not placed");
      break;
    }
  }
  if (!s->renderer->render(scene, &out->sheet.snapshot, error)) return false;
  return true;
}

bool Eval::run_variant(const Variant& v, int index, std::vector<Cell>* cells) {
  SessionOptions so = opt_.session;
  so.model = v.model;
  so.out = opt_.session.out + "/" + v.name;
  so.domain = opt_.session.domain + index;
  so.lockstep = true;
  so.allow_no_spatial_mlp = true;  // the baseline has none: it is what the spatial MLP is compared with
  auto s = std::make_unique<RigSession>();
  if (!finish_session_options("pointact-rig eval", &so) || !s->start(so, "pointact-rig eval")) return false;
  dds::Writer<msgs::SimTick> ticks;
  if (const Status st = ticks.create(s->pp.handle()); !st.is_ok()) {
    std::fprintf(stderr, "pointact-rig eval: %s\n", st.message());
    return false;
  }
  for (int i = 0; i < 200 && ticks.matched_readers() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (ticks.matched_readers() == 0) {
    std::fprintf(stderr, "pointact-rig eval: pointactd's sim_tick reader did not match within 4 s (lockstep off?)\n");
    s->stop();
    return false;
  }
  if (opt_.trace) {
    trace_ = std::fopen((so.out + "/trace.csv").c_str(), "w");
    if (trace_ != nullptr) {
      std::fprintf(trace_, "episode,t_s,tcp_x_m,tcp_y_m,tcp_z_m,width_m,carried,subgoal,chunk_kind,executor\n");
    }
  }
  struct CloseTrace {
    std::FILE** f;
    ~CloseTrace() {
      if (*f != nullptr) std::fclose(*f), *f = nullptr;
    }
  } close_trace{&trace_};
  std::uint64_t id = 1000 * static_cast<std::uint64_t>(index + 1);
  for (Condition c : opt_.conditions) {
    Cell cell;
    cell.variant = v.name;
    cell.condition = c;
    const auto w0 = std::chrono::steady_clock::now();
    for (int e = 0; e < opt_.episodes; ++e) {
      const EpisodeSetup setup = sample_episode(c, opt_.seed + static_cast<std::uint64_t>(e));
      Outcome out;
      std::string err;
      if (!run_episode(s.get(), &ticks, setup, ++id, &out, &err)) {
        std::fprintf(stderr, "pointact-rig eval: %s, %s episode %d: %s\n", v.name.c_str(), to_string(c), e,
                     err.c_str());
        s->stop();
        return false;
      }
      cell.successes += out.success ? 1 : 0;
      ++cell.n;
      if (opt_.verbose) {
        std::printf(
            "  episode %d (%s, seed %llu): \"%s\": %s after %.1f s, object %.0f mm from the placement's centre\n", e,
            to_string(c), static_cast<unsigned long long>(setup.seed), setup.task.instruction().c_str(),
            out.success ? "SUCCESS" : ("failed (" + out.why + ")").c_str(), out.time_s, 1e3 * out.error_m);
      }
      cell.outcomes.push_back(std::move(out));
      if ((e + 1) % 10 == 0 || e + 1 == opt_.episodes) {
        std::printf("  %s, %s: %d / %d episodes, %d successes (%.0f s)\n", v.name.c_str(), to_string(c), e + 1,
                    opt_.episodes, cell.successes,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
        std::fflush(stdout);
      }
    }
    wilson(cell.successes, cell.n, &cell.lo, &cell.hi);
    cells->push_back(std::move(cell));
  }
  s->stop();
  return true;
}

bool write_chart(const std::string& path, const std::vector<Cell>& cells, const std::vector<Variant>& variants,
                 const std::vector<Condition>& conditions, std::string* error) {
  const int W = 720, H = 400, left = 60, bottom = 60, top = 40;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const int plot_h = H - bottom - top;
  for (int p = 0; p <= 100; p += 25) {
    const int y = H - bottom - plot_h * p / 100;
    cv::line(img, {left, y}, {W - 20, y}, cv::Scalar(225, 225, 225), 1);
    cv::putText(img, std::to_string(p) + "%", {10, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(60, 60, 60), 1,
                cv::LINE_AA);
  }
  const cv::Scalar colours[] = {cv::Scalar(160, 160, 160), cv::Scalar(40, 110, 230), cv::Scalar(60, 170, 60)};
  const int group_w = (W - left - 40) / static_cast<int>(conditions.size());
  const int bar_w = group_w / (static_cast<int>(variants.size()) + 1);
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    const int gx = left + static_cast<int>(ci) * group_w + bar_w / 2;
    cv::putText(img, to_string(conditions[ci]), {gx, H - bottom + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (std::size_t vi = 0; vi < variants.size(); ++vi) {
      for (const Cell& c : cells) {
        if (c.variant != variants[vi].name || c.condition != conditions[ci]) continue;
        const double rate = c.n > 0 ? static_cast<double>(c.successes) / c.n : 0;
        const int x = gx + static_cast<int>(vi) * bar_w;
        const int y = H - bottom - static_cast<int>(plot_h * rate);
        cv::rectangle(img, {x, y}, {x + bar_w - 6, H - bottom}, colours[vi % 3], cv::FILLED);
        const int ylo = H - bottom - static_cast<int>(plot_h * c.lo),
                  yhi = H - bottom - static_cast<int>(plot_h * c.hi);
        const int xm = x + (bar_w - 6) / 2;
        cv::line(img, {xm, ylo}, {xm, yhi}, cv::Scalar(0, 0, 0), 1);
        cv::line(img, {xm - 4, ylo}, {xm + 4, ylo}, cv::Scalar(0, 0, 0), 1);
        cv::line(img, {xm - 4, yhi}, {xm + 4, yhi}, cv::Scalar(0, 0, 0), 1);
      }
    }
  }
  for (std::size_t vi = 0; vi < variants.size(); ++vi) {
    const int x = left + 10 + static_cast<int>(vi) * 160;
    cv::rectangle(img, {x, 12}, {x + 14, 26}, colours[vi % 3], cv::FILLED);
    cv::putText(img, variants[vi].name, {x + 20, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  cv::putText(img, "success rate, 95% Wilson interval", {W - 280, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  if (!cv::imwrite(path, img)) {
    *error = path + ": cannot write PNG";
    return false;
  }
  return true;
}

int Eval::run() {
  std::error_code ec;
  std::filesystem::create_directories(opt_.session.out, ec);
  std::string err;
  // Each checkpoint → an int8 device model, with the converter users run.
  for (Variant& v : opt_.variants) {
    if (!v.model.empty()) continue;
    v.model = opt_.session.out + "/" + v.name + ".int8.safetensors";
    const std::string cmd = opt_.convert + " convert --checkpoint '" + v.checkpoint +
                            "' --embodiment new_embodiment --precision int8 --out '" + v.model + "' > '" +
                            opt_.session.out + "/" + v.name + ".convert.log' 2>&1";
    std::printf("converting %s: %s\n", v.name.c_str(), v.checkpoint.c_str());
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "pointact-rig eval: pointact-convert failed for %s:\n%s", v.name.c_str(),
                   read_log(opt_.session.out + "/" + v.name + ".convert.log").c_str());
      return 1;
    }
  }
  sim_ns_ = core::now_ns();
  std::vector<Cell> cells;
  const auto w0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < opt_.variants.size(); ++i) {
    std::printf("== %s (%s): pointactd in lockstep, %d episodes per condition\n", opt_.variants[i].name.c_str(),
                opt_.variants[i].model.c_str(), opt_.episodes);
    if (!run_variant(opt_.variants[i], static_cast<int>(i), &cells)) return 1;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  // table.md / table.json
  std::string md = "| variant | condition | success | rate | 95 % Wilson interval |\n|---|---|---|---|---|\n";
  core::JsonWriter j;
  j.begin_object()
      .str("machine", RigSession::machine_description())
      .str("mode", "lockstep (simulated time advanced per pointactd tick)")
      .integer("episodes_per_cell", opt_.episodes)
      .integer("first_seed", static_cast<long long>(opt_.seed))
      .integer("execute_steps", opt_.execute_steps)
      .num("success_radius_m", kSuccessRadiusM)
      .num("time_limit_s", kMaxEpisodeS)
      .num("wall_s", wall_s)
      .begin_array("cells");
  char line[256];
  for (const Cell& c : cells) {
    const double rate = c.n > 0 ? 100.0 * c.successes / c.n : 0;
    std::snprintf(line, sizeof line, "| %s | %s | %d / %d | %.0f %% | %.0f – %.0f %% |\n", c.variant.c_str(),
                  to_string(c.condition), c.successes, c.n, rate, 100 * c.lo, 100 * c.hi);
    md += line;
    j.begin_object()
        .str("variant", c.variant)
        .str("condition", to_string(c.condition))
        .integer("episodes", c.n)
        .integer("successes", c.successes)
        .num("rate", c.n > 0 ? static_cast<double>(c.successes) / c.n : 0)
        .num("wilson_lo", c.lo)
        .num("wilson_hi", c.hi);
    j.begin_array("episodes");
    for (const Outcome& o : c.outcomes) {
      j.begin_object()
          .boolean("success", o.success)
          .boolean("grounded", o.grounded)
          .num("time_s", o.time_s)
          .num("error_m", o.error_m)
          .integer("motion_chunks", o.motion_chunks)
          .integer("hold_chunks", o.hold_chunks)
          .str("why", o.why)
          .end_object();
    }
    j.end_array().end_object();
  }
  j.end_array().end_object();
  std::snprintf(
      line, sizeof line,
      "\nSuccess: the object released and resting on the placement, its centre within %.0f cm (xy) of "
      "the placement's centre, within %.0f s. Lockstep mode, the first %d steps of a chunk executed before the "
      "newest takes over; %.0f s of wall time on %s.\n",
      100 * kSuccessRadiusM, kMaxEpisodeS, opt_.execute_steps, wall_s, RigSession::machine_description().c_str());
  md += line;
  const std::string out = opt_.session.out;
  Status st = core::write_text_file(out + "/table.md", md);
  if (st.is_ok()) st = core::write_text_file(out + "/table.json", j.text() + "\n");
  if (!st.is_ok()) {
    std::fprintf(stderr, "pointact-rig eval: %s\n", st.message());
    return 1;
  }
  // Contact sheet: per variant and condition, the first success and the first failure.
  std::vector<EpisodeResult> sheet;
  for (const Cell& c : cells) {
    for (bool want : {true, false}) {
      for (const Outcome& o : c.outcomes) {
        if (o.success != want) continue;
        EpisodeResult r = o.sheet;
        r.spec.name = c.variant + ", " + r.spec.name + (o.success ? ": success" : ": FAILED (" + o.why + ")");
        sheet.push_back(std::move(r));
        break;
      }
    }
  }
  if (!write_chart(out + "/chart.png", cells, opt_.variants, opt_.conditions, &err) ||
      !write_contact_sheet(out + "/contact_sheet.png", sheet, &err)) {
    std::fprintf(stderr, "pointact-rig eval: %s\n", err.c_str());
    return 1;
  }
  std::printf("\n%s\nwrote %s/table.md, table.json, chart.png, contact_sheet.png\n", md.c_str(), out.c_str());
  // An episode without a grounding is the rig's failure (the oracle always answers), not the policy's.
  int ungrounded = 0;
  for (const Cell& c : cells) {
    for (const Outcome& o : c.outcomes) ungrounded += o.grounded ? 0 : 1;
  }
  if (ungrounded > 0) {
    std::fprintf(stderr, "pointact-rig eval: %d episode(s) got no grounding: the VLM path failed, the table is void\n",
                 ungrounded);
    return 1;
  }
  if (opt_.min_success >= 0) {
    for (const Cell& c : cells) {
      if (c.condition != Condition::kInDistribution) continue;
      const double rate = c.n > 0 ? static_cast<double>(c.successes) / c.n : 0;
      if (rate < opt_.min_success) {
        std::printf("CHECK FAILED: %s in-distribution %d / %d is below %.0f %%\n", c.variant.c_str(), c.successes, c.n,
                    100 * opt_.min_success);
        return 1;
      }
    }
    std::printf("check passed: every variant's in-distribution success rate is at least %.0f %%\n",
                100 * opt_.min_success);
  }
  return 0;
}

}  // namespace

int eval_main(const std::vector<std::string>& args) {
  const char* tool = "pointact-rig eval";
  Options o;
  o.session.domain = 70;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--variant" || a == "--model-variant") {
      const std::string* v = option_value(tool, args, &i);
      if (v == nullptr) return 2;
      const std::size_t eq = v->find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == v->size()) {
        std::fprintf(stderr, "%s: %s takes NAME=PATH, not '%s'\n", tool, a.c_str(), v->c_str());
        return 2;
      }
      Variant var;
      var.name = v->substr(0, eq);
      (a == "--variant" ? var.checkpoint : var.model) = std::filesystem::absolute(v->substr(eq + 1)).string();
      o.variants.push_back(var);
    } else if (a == "--pointact-convert") {
      const std::string* v = option_value(tool, args, &i);
      if (v == nullptr) return 2;
      o.convert = *v;
    } else if (a == "--episodes") {
      const std::string* v = option_value(tool, args, &i);
      if (v == nullptr) return 2;
      o.episodes = static_cast<int>(core::int_arg(tool, "--episodes", *v, 1, 100000));
    } else if (a == "--seed") {
      const std::string* v = option_value(tool, args, &i);
      if (v == nullptr) return 2;
      o.seed = static_cast<std::uint64_t>(core::int_arg(tool, "--seed", *v, 0, 1LL << 40));
    } else if (a == "--conditions") {
      const std::string* v = option_value(tool, args, &i);
      if (v == nullptr) return 2;
      o.conditions.clear();
      std::size_t p = 0;
      while (p <= v->size()) {
        const std::size_t q = std::min(v->find(',', p), v->size());
        Condition c;
        if (!parse_condition(v->substr(p, q - p), &c)) {
          std::fprintf(stderr, "%s: --conditions: '%s' is none of in_distribution, position, task\n", tool,
                       v->substr(p, q - p).c_str());
          return 2;
        }
        o.conditions.push_back(c);
        p = q + 1;
      }
    } else if (a == "--verbose") {
      o.verbose = true;
    } else if (a == "--trace") {
      o.trace = true;
    } else if (a == "--execute-steps") {
      const std::string* v = option_value(tool, args, &i);
      if (v == nullptr) return 2;
      o.execute_steps = static_cast<int>(core::int_arg(tool, "--execute-steps", *v, 1, 64));
    } else if (a == "--check-min-success") {
      const std::string* v = option_value(tool, args, &i);
      if (v == nullptr) return 2;
      o.min_success = core::number_arg(tool, "--check-min-success", *v, 0, 1);
    } else if (a == "--model") {
      std::fprintf(stderr, "%s: give models as --variant NAME=CHECKPOINT or --model-variant NAME=MODEL\n", tool);
      return 2;
    } else if (!parse_session_option(tool, args, &i, &o.session)) {
      return 2;
    }
  }
  if (o.variants.empty()) {
    std::fprintf(stderr, "%s: at least one --variant NAME=CHECKPOINT (or --model-variant NAME=MODEL) is needed\n",
                 tool);
    return 2;
  }
  for (const Variant& v : o.variants) {
    if (!v.checkpoint.empty() && o.convert.empty()) {
      std::fprintf(stderr, "%s: --variant needs --pointact-convert BIN (checkpoints are converted to int8)\n", tool);
      return 2;
    }
  }
  if (!o.session.security.empty()) {
    std::fprintf(stderr, "%s: --security: pointactd refuses lockstep with DDS Security (simulation only)\n", tool);
    return 2;
  }
  o.session.model = "(per variant)";
  if (o.session.out.empty()) {
    std::fprintf(stderr, "%s: --out DIR is required\n", tool);
    return 2;
  }
  o.session.out = std::filesystem::absolute(o.session.out).string();
  return Eval(o).run();
}

}  // namespace pointact::rig
