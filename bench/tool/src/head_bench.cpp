// pointact-bench head: chunk latency of the full head (GR00T N1.6's DiT or π0.5's expert, as the model
// says) per (horizon, precision, threads, K/V cache), with the floor max(int8 MACs / int8 peak + fp32
// MACs / fp32 peak, weight bytes / DRAM bandwidth) computed from the loaded model's own counts.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "head_inputs.h"
#include "machine_report.h"
#include "pointact/bench/machine_probe.h"
#include "pointact/core/json_writer.h"
#include "pointact/kernels/thread_pool.h"
#include "pointact/models/gr00t_head.h"
#include "pointact/models/pi05_head.h"
#include "pointact/models/safetensors.h"
#include "report_io.h"
#include "stats.h"

namespace pointact::bench {
namespace {

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// max that propagates an undefined (NaN) compute floor instead of hiding it.
double floor_of(double compute_ms, double memory_ms) {
  return std::isnan(compute_ms) ? compute_ms : std::max(compute_ms, memory_ms);
}

struct Row {
  std::string checkpoint, architecture, precision, kv;
  int horizon = 0, vl_tokens = 0, threads = 0;  // vl_tokens: GR00T's VL tokens or π0.5's prefix rows
  Summary ms;
  models::Gr00tHeadProfile profile;  // runs == 0: not profiled
  models::Gr00tHeadCost cost;
  double floor_compute_ms = 0, floor_memory_ms = 0, load_s = 0;
  std::vector<double> chunk_ms;    // every timed chunk
  std::vector<double> handoff_ns;  // 2+ threads: the core-to-core handoff probed just before each timed chunk
};

// A VM's vCPUs can move between chiplets during a run (bench/README.md, "Where the threads sit"): the
// chunks split by the handoff probed before each, when the probes differ by more than 2×.
std::string placement_split(const Row& r) {
  if (r.handoff_ns.size() < 2 || r.handoff_ns.size() != r.chunk_ms.size()) return "";
  const auto [lo, hi] = std::minmax_element(r.handoff_ns.begin(), r.handoff_ns.end());
  if (*hi < 2 * *lo) return "";
  const double cut = std::sqrt(*lo * *hi);  // geometric middle of the two clusters
  std::vector<double> near, far;
  for (std::size_t i = 0; i < r.chunk_ms.size(); ++i) (r.handoff_ns[i] < cut ? near : far).push_back(r.chunk_ms[i]);
  const Summary a = summarize(near), b = summarize(far);
  char line[256];
  std::snprintf(
      line, sizeof line,
      "%d chunks with a handoff under %.0f ns: p50 %.1f ms; %d with a longer one (up to %.0f ns): p50 %.1f ms", a.n,
      cut, a.p50, b.n, *hi, b.p50);
  return line;
}

// The floor of some work (a chunk, or one part of its profile) from the machine's figures for its thread
// count: compute and memory apart, the floor the larger. A peak the probe could not measure (scalar path)
// leaves the compute floor undefined (NaN), not smaller.
struct Floor {
  double compute_ms = 0, memory_ms = 0;
  double ms() const { return floor_of(compute_ms, memory_ms); }
  const char* bound() const { return compute_ms >= memory_ms ? "compute" : "memory"; }
};
Floor floor_for(const MachineFigures& machine, int threads, const models::HeadCost& work) {
  const double i8 = machine.int8_gmacs.at(threads), f32 = machine.fp32_gmacs.at(threads);
  const double bw = machine.read_gbs.at(threads);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Floor f;
  f.compute_ms = (work.int8_macs > 0 ? (i8 > 0 ? work.int8_macs / (i8 * 1e6) : nan) : 0.0) +
                 (work.fp32_macs > 0 ? (f32 > 0 ? work.fp32_macs / (f32 * 1e6) : nan) : 0.0);
  // Memory: the weights and the K/V the attention reads (both stream from DRAM at these sizes).
  f.memory_ms = (work.weight_bytes + work.kv_bytes) / (bw * 1e6);
  return f;
}

void set_floor(const MachineFigures& machine, Row* r) {
  const Floor f = floor_for(machine, r->threads, r->cost);
  r->floor_compute_ms = f.compute_ms;
  r->floor_memory_ms = f.memory_ms;
}

// A part's work per chunk (its profile sums every profiled chunk).
models::HeadCost per_chunk(const models::HeadCost& c, double runs) {
  return {c.int8_macs / runs, c.fp32_macs / runs, c.weight_bytes / runs, c.kv_bytes / runs};
}

// Where the profiled chunks' time went, per kind of work: ms per chunk, share, each part's own floor (its
// work alone against the machine's figures) and the time above it, and the rates it reached. Explains a
// chunk's distance from its floor part by part. The parts' floors add up to at least the chunk's: that
// one lets the compute of one part overlap the weight streaming of another, which separate phases cannot.
// Where a peak could not be measured (scalar path) the floors are undefined and said so.
std::string profile_table(const models::Gr00tHeadProfile& p, const MachineFigures& machine, int threads) {
  const double runs = p.runs;
  std::string t =
      "| work | calls / chunk | ms / chunk | share | floor ms (bound) | measured / floor | above floor ms | weight "
      "GB/s | GMAC/s |\n|---|---|---|---|---|---|---|---|---|\n";
  double parts_ns = 0, floors_ms = 0, above_ms = 0;
  char b[320];
  for (int i = 0; i < static_cast<int>(models::HeadPart::kCount); ++i) {
    const models::Gr00tHeadProfile::Part& q = p.parts[i];
    if (q.calls == 0) continue;
    parts_ns += q.ns;
    const double s = q.ns / 1e9, ms = q.ns / 1e6 / runs;
    const Floor f = floor_for(machine, threads, per_chunk(q.work, runs));
    const double macs = q.work.int8_macs + q.work.fp32_macs;
    const bool defined = f.ms() == f.ms();  // NaN: a peak the probe could not measure
    char gbs[32] = "", gmacs[32] = "", fl[48] = "no work counted", ratio[32] = "", above[32] = "";
    if (q.work.weight_bytes > 0 && s > 0) std::snprintf(gbs, sizeof gbs, "%.1f", q.work.weight_bytes / 1e9 / s);
    if (macs > 0 && s > 0) std::snprintf(gmacs, sizeof gmacs, "%.0f", macs / 1e9 / s);
    if (!defined) {
      std::snprintf(fl, sizeof fl, "undefined (a peak not measured)");
    } else {
      if (f.ms() > 0) {
        std::snprintf(fl, sizeof fl, "%.2f (%s)", f.ms(), f.bound());
        std::snprintf(ratio, sizeof ratio, "%.2f", ms / f.ms());
      }
      std::snprintf(above, sizeof above, "%.2f", ms - f.ms());
      floors_ms += f.ms();
      above_ms += ms - f.ms();
    }
    std::snprintf(b, sizeof b, "| %s | %.0f | %.2f | %.1f %% | %s | %s | %s | %s | %s |\n",
                  models::head_part_name(static_cast<models::HeadPart>(i)), static_cast<double>(q.calls) / runs, ms,
                  100.0 * q.ns / p.total_ns, fl, ratio, above, gbs, gmacs);
    t += b;
  }
  const double between_ms = (p.total_ns - parts_ns) / 1e6 / runs;
  const Floor chunk = floor_for(machine, threads, per_chunk(models::profile_work(p), runs));
  const double chunk_ms = p.total_ns / 1e6 / runs;
  std::snprintf(b, sizeof b, "| (between ops: loop, clock reads) | | %.2f | %.1f %% | | | %.2f | | |\n", between_ms,
                100.0 * (p.total_ns - parts_ns) / p.total_ns, between_ms);
  t += b;
  if (chunk.ms() != chunk.ms()) {
    std::snprintf(b, sizeof b,
                  "| whole chunk | | %.2f | | undefined (a peak not measured) | | | | |\n\nNo floors: the probe "
                  "could not measure a peak this work needs.\n",
                  chunk_ms);
    return t + b;
  }
  std::snprintf(b, sizeof b, "| whole chunk | | %.2f | | %.2f (%s) | %.2f | %.2f | | |\n", chunk_ms, chunk.ms(),
                chunk.bound(), chunk_ms / chunk.ms(), chunk_ms - chunk.ms());
  t += b;
  std::snprintf(b, sizeof b,
                "\nThe parts' own floors add up to %.2f ms, %.2f above the chunk's (which overlaps one part's compute "
                "with another's weight streaming); the parts run %.2f ms above their floors, and %.2f ms go between "
                "ops.\n",
                floors_ms, floors_ms - chunk.ms(), above_ms, between_ms);
  t += b;
  return t;
}

// The head under test, whichever architecture: one chunk for a backbone sample id (a new id: the VL K/V or
// the prefix cache are recomputed), its work, its inputs for the peer.
struct Subject {
  std::string architecture;
  int horizon = 0, action_dim = 0, tokens = 0;
  bool can_profile = false;
  std::function<Status(std::uint64_t, float*, kernels::ThreadPool*, models::Gr00tHeadProfile*)> run;
  std::function<models::HeadCost(bool warm)> cost;
  std::function<std::string(const std::string& path)> save_inputs;
};

Status load_subject(const std::string& ck, const Options& o, kernels::Isa isa, int max_threads,
                    models::Precision precision, Subject* s) {
  if (models::Pi05Head::is_pi05(ck)) {
    std::unique_ptr<models::Pi05Head> loaded;
    POINTACT_RETURN_IF_ERROR(models::Pi05Head::load(ck, isa, o.prefix_tokens, max_threads, precision, &loaded));
    std::shared_ptr<models::Pi05Head> head(std::move(loaded));
    const models::Pi05HeadDims& d = head->dims();
    auto in = std::make_shared<Pi05Inputs>(make_pi05_inputs(d, o.prefix_tokens, 7));
    s->architecture = "pi0.5";
    s->horizon = d.horizon;
    s->action_dim = d.action_dim;
    s->tokens = o.prefix_tokens;
    s->run = [head, in](std::uint64_t id, float* chunk, kernels::ThreadPool* pool, models::Gr00tHeadProfile*) {
      return head->run(in->view(id), chunk, pool);
    };
    const int valid = static_cast<int>(std::count(in->valid.begin(), in->valid.end(), 1));
    s->cost = [head, valid, tokens = o.prefix_tokens](bool warm) { return head->cost(tokens, warm, valid); };
    s->save_inputs = [in, d](const std::string& path) { return save_pi05_inputs(path, *in, d); };
    return Status::ok();
  }
  std::string err;
  std::shared_ptr<models::Gr00tHead> head =
      models::Gr00tHead::load(ck, o.embodiment, isa, o.vl_tokens, max_threads, &err, precision);
  if (!head) return Status::error(StatusCode::kFormat, "%s", err.c_str());
  const models::Gr00tHeadDims& d = head->dims();
  auto in = std::make_shared<HeadInputs>(make_head_inputs(d, o.vl_tokens, 7));
  s->architecture = "gr00t_n1.6";
  s->horizon = d.horizon;
  s->action_dim = d.action_dim;
  s->tokens = o.vl_tokens;
  s->can_profile = true;
  s->run = [head, in](std::uint64_t id, float* chunk, kernels::ThreadPool* pool, models::Gr00tHeadProfile* profile) {
    return profile != nullptr ? head->run_profiled(in->view(id), chunk, pool, profile)
                              : head->run(in->view(id), chunk, pool);
  };
  int image_keys = 0;
  for (const std::uint8_t m : in->image_mask) image_keys += m;
  s->cost = [head, image_keys, tokens = o.vl_tokens](bool warm) {
    return head->cost(tokens, warm, tokens - image_keys, image_keys);
  };
  s->save_inputs = [in, d](const std::string& path) { return save_head_inputs(path, *in, d); };
  return Status::ok();
}

}  // namespace

int run_head(const Options& o) {
  const kernels::IsaChoice isa = kernels::choose_isa_from_env();
  if (isa.error != nullptr) {
    std::fprintf(stderr, "pointact-bench: %s\n", isa.error);
    return 2;
  }
  int max_threads = 1;
  for (const int t : o.threads) max_threads = t > max_threads ? t : max_threads;
  if (!o.save_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.save_dir, ec);
    if (ec) {
      std::fprintf(stderr, "pointact-bench head: cannot create %s: %s\n", o.save_dir.c_str(), ec.message().c_str());
      return 1;
    }
  }
  MachineFigures machine;  // measured after the first model loads, so a bad path fails in seconds
  bool measured = false;
  std::vector<Row> rows;
  for (const std::string& ck : o.checkpoints) {
    for (const std::string& prec : o.precisions) {
      std::fprintf(stderr, "head: loading %s (%s, %s, up to %d threads) ...\n", ck.c_str(), prec.c_str(),
                   kernels::isa_name(isa.isa), max_threads);
      const double l0 = now_ms();
      Subject head;
      if (const Status st = load_subject(ck, o, isa.isa, max_threads,
                                         prec == "int8" ? models::Precision::kInt8 : models::Precision::kFp32, &head);
          !st.is_ok()) {
        std::fprintf(stderr, "pointact-bench head: %s\n", st.message());
        return 1;
      }
      const double load_s = (now_ms() - l0) / 1e3;
      if (!measured) {
        machine = measure_machine(isa, o.threads);
        measured = true;
      }
      const Subject& d = head;
      std::vector<float> chunk(static_cast<std::size_t>(d.horizon) * d.action_dim);
      if (!o.save_dir.empty()) {
        const std::string ipath = o.save_dir + "/inputs-h" + std::to_string(d.horizon) + ".safetensors";
        if (std::string e = head.save_inputs(ipath); !e.empty()) {
          std::fprintf(stderr, "pointact-bench head: %s\n", e.c_str());
          return 1;
        }
      }
      std::uint64_t sample = 1;
      for (const int t : o.threads) {
        kernels::ThreadPool pool(t);
        for (const std::string& kv : o.kv) {
          const bool warm = kv == "warm";
          const std::uint64_t fixed = ++sample;
          std::vector<double> ms, handoff;
          for (int i = 0; i < o.warmup + o.chunks; ++i) {
            const std::uint64_t id = warm ? fixed : ++sample;  // cold: a new VL sample every chunk
            // Under 1 ms, outside the timing; it also leaves the workers awake, as a pipeline's ticks do.
            const double handoff_ns = t > 1 ? bench::measure_core_to_core_ns(pool, 1000, 1) : 0;
            const double t0 = now_ms();
            if (const Status st = head.run(id, chunk.data(), &pool, nullptr); !st.is_ok()) {
              std::fprintf(stderr, "pointact-bench head: %s\n", st.message());
              return 1;
            }
            if (i >= o.warmup) {
              ms.push_back(now_ms() - t0);
              if (t > 1) handoff.push_back(handoff_ns);
            }
          }
          Row r;
          r.chunk_ms = ms;
          r.handoff_ns = handoff;
          for (int i = 0; i < (head.can_profile ? o.profile_chunks : 0); ++i) {
            const std::uint64_t id = warm ? fixed : ++sample;
            if (const Status st = head.run(id, chunk.data(), &pool, &r.profile); !st.is_ok()) {
              std::fprintf(stderr, "pointact-bench head: %s\n", st.message());
              return 1;
            }
          }
          r.checkpoint = ck;
          r.architecture = head.architecture;
          r.precision = prec;
          r.kv = kv;
          r.horizon = d.horizon;
          r.vl_tokens = head.tokens;
          r.threads = t;
          r.ms = summarize(ms);
          r.cost = head.cost(warm);
          r.load_s = load_s;
          set_floor(machine, &r);
          const double floor = floor_of(r.floor_compute_ms, r.floor_memory_ms);
          std::fprintf(
              stderr,
              "head: %s H %d, %s, %d thread(s), K/V %s: p50 %.1f ms, p90 %.1f, p99 %.1f (%d chunks); floor %.1f ms "
              "(%s-bound, first probe), ratio %.2f\n",
              head.architecture.c_str(), d.horizon, prec.c_str(), t, kv.c_str(), r.ms.p50, r.ms.p90, r.ms.p99, r.ms.n,
              floor, r.floor_compute_ms >= r.floor_memory_ms ? "compute" : "memory", r.ms.p50 / floor);
          if (const std::string split = placement_split(r); !split.empty()) {
            std::fprintf(stderr, "head: %d threads: %s\n", t, split.c_str());
          }
          if (r.profile.runs > 0) std::fputs(profile_table(r.profile, machine, t).c_str(), stderr);
          rows.push_back(r);
          if (!o.save_dir.empty() && t == o.threads.front() && kv == o.kv.front()) {
            const std::string opath =
                o.save_dir + "/pointact-h" + std::to_string(d.horizon) + "-" + prec + ".safetensors";
            if (std::string e = models::write_safetensors(
                    opath, {{"action_chunk", models::DType::kF32, {d.horizon, d.action_dim}, chunk.data()}}, {});
                !e.empty()) {
              std::fprintf(stderr, "pointact-bench head: %s\n", e.c_str());
              return 1;
            }
          }
        }
      }
    }
  }

  // The probe again, now that the timed work is done; the floors use the better figures of the two.
  remeasure_machine(isa, &machine);
  for (Row& r : rows) {
    set_floor(machine, &r);
    const double floor = floor_of(r.floor_compute_ms, r.floor_memory_ms);
    std::fprintf(stderr,
                 "head: H %d, %s, %d thread(s), K/V %s: with both probes, floor %.1f ms (%s-bound), ratio %.2f\n",
                 r.horizon, r.precision.c_str(), r.threads, r.kv.c_str(), floor,
                 r.floor_compute_ms >= r.floor_memory_ms ? "compute" : "memory", r.ms.p50 / floor);
  }

  core::JsonWriter w;
  w.begin_object();
  w.str("report", "pointact-bench head");
  write_machine(machine, &w);
  w.begin_array("head");
  for (const Row& r : rows) {
    const double floor = floor_of(r.floor_compute_ms, r.floor_memory_ms);
    w.begin_object();
    w.str("checkpoint", r.checkpoint).str("architecture", r.architecture).integer("horizon", r.horizon);
    w.integer(r.architecture == "pi0.5" ? "prefix_tokens" : "vl_tokens", r.vl_tokens);
    w.str("precision", r.precision).integer("threads", r.threads).str("kv_cache", r.kv).integer("chunks", r.ms.n);
    w.num("p50_ms", r.ms.p50).num("p90_ms", r.ms.p90).num("p99_ms", r.ms.p99).num("mean_ms", r.ms.mean);
    w.num("min_ms", r.ms.min).num("max_ms", r.ms.max);
    w.num("int8_gmac", r.cost.int8_macs / 1e9).num("fp32_gmac", r.cost.fp32_macs / 1e9);
    w.num("weight_gb_streamed", r.cost.weight_bytes / 1e9).num("kv_gb_read", r.cost.kv_bytes / 1e9);
    w.num("floor_compute_ms", r.floor_compute_ms).num("floor_memory_ms", r.floor_memory_ms).num("floor_ms", floor);
    w.str("bound", std::isnan(r.floor_compute_ms)            ? "undefined (a peak could not be measured)"
                   : r.floor_compute_ms >= r.floor_memory_ms ? "compute"
                                                             : "memory");
    w.num("ratio_to_floor", r.ms.p50 / floor).num("load_s", r.load_s);
    w.begin_array("chunk_ms");
    for (const double v : r.chunk_ms) w.num(nullptr, v);
    w.end_array();
    if (!r.handoff_ns.empty()) {
      w.begin_array("core_to_core_ns_before_each_chunk");
      for (const double v : r.handoff_ns) w.num(nullptr, v);
      w.end_array();
    }
    if (r.profile.runs > 0) {
      w.begin_object("profile")
          .integer("chunks", r.profile.runs)
          .num("ms_per_chunk", r.profile.total_ns / 1e6 / r.profile.runs);
      w.begin_array("parts");
      for (int i = 0; i < static_cast<int>(models::HeadPart::kCount); ++i) {
        const models::Gr00tHeadProfile::Part& q = r.profile.parts[i];
        w.begin_object().str("work", models::head_part_name(static_cast<models::HeadPart>(i)));
        w.num("ms_per_chunk", q.ns / 1e6 / r.profile.runs)
            .num("calls_per_chunk", static_cast<double>(q.calls) / r.profile.runs);
        const models::HeadCost work = per_chunk(q.work, r.profile.runs);
        const Floor f = floor_for(machine, r.threads, work);
        w.num("int8_gmac_per_chunk", work.int8_macs / 1e9).num("fp32_gmac_per_chunk", work.fp32_macs / 1e9);
        w.num("weight_gb_per_chunk", work.weight_bytes / 1e9).num("kv_gb_per_chunk", work.kv_bytes / 1e9);
        w.num("floor_compute_ms", f.compute_ms).num("floor_memory_ms", f.memory_ms);
        w.end_object();
      }
      w.end_array().end_object();
    }
    w.end_object();
  }
  w.end_array();
  w.end_object();
  const std::string json = w.text() + "\n";

  std::string md = "Machine: " + machine_line(machine) + "\n\n";
  md +=
      "| model | horizon | precision | threads | K/V | p50 ms | p90 ms | p99 ms | GMAC int8 / fp32 | GB weights | "
      "floor ms | "
      "measured / floor |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    const double floor = floor_of(r.floor_compute_ms, r.floor_memory_ms);
    char b[320];
    std::snprintf(b, sizeof b,
                  "| %s | %d | %s | %d | %s | %.1f | %.1f | %.1f | %.1f / %.1f | %.2f | %.1f (%s) | %.2f |\n",
                  r.architecture.c_str(), r.horizon, r.precision.c_str(), r.threads, r.kv.c_str(), r.ms.p50, r.ms.p90,
                  r.ms.p99, r.cost.int8_macs / 1e9, r.cost.fp32_macs / 1e9, r.cost.weight_bytes / 1e9, floor,
                  r.floor_compute_ms >= r.floor_memory_ms ? "compute" : "memory", r.ms.p50 / floor);
    md += b;
  }
  for (const Row& r : rows) {
    if (r.profile.runs == 0) continue;
    char b[200];
    std::snprintf(b, sizeof b, "\nProfile: H %d, %s, %d thread(s), K/V %s, %d chunks with every op timed\n\n",
                  r.horizon, r.precision.c_str(), r.threads, r.kv.c_str(), r.profile.runs);
    md += b + profile_table(r.profile, machine, r.threads);
  }
  return write_reports("head", o, json, md) ? 0 : 1;
}

}  // namespace pointact::bench
