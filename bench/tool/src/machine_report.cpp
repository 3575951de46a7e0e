#include "machine_report.h"

#include <algorithm>
#include <cstdio>

#include "pointact/bench/machine_probe.h"
#include "pointact/kernels/thread_pool.h"

namespace pointact::bench {

MachineFigures measure_machine(const kernels::IsaChoice& isa, const std::vector<int>& threads) {
  MachineFigures m;
  m.cpu = cpu_model();
  m.cpus = online_cpus();
  m.isa = isa.isa;
  m.detected = isa.detected;
  for (const int t : threads) {
    if (m.int8_gmacs.count(t) != 0) continue;
    kernels::ThreadPool pool(t);
    const PeakResult i8 = measure_int8_peak(isa.isa, pool);
    const PeakResult f32 = measure_fp32_peak(isa.isa, pool);
    m.int8_gmacs[t] = i8.gmacs;
    m.fp32_gmacs[t] = f32.gmacs;
    m.int8_instruction = i8.instruction;
    m.fp32_instruction = f32.instruction;
    const ReadBandwidth bw = measure_read_bandwidth(isa.isa, pool, std::size_t{1} << 30, 3);
    m.read_gbs[t] = bw.gbs;
    m.read_method[t] = bw.method;
    m.read_gbs_probes[t].push_back(bw.gbs);
    if (t >= 2) m.core_to_core_ns[t].push_back(measure_core_to_core_ns(pool));
    std::fprintf(stderr,
                 "machine: %d thread(s): int8 %.0f GMAC/s (%s), fp32 %.0f GMAC/s (%s), DRAM read %.1f GB/s (best of: "
                 "streaming %.1f, 4 prefetched streams %.1f, non-temporal %.1f, GEMV %.1f)",
                 t, i8.gmacs, i8.instruction, f32.gmacs, f32.instruction, bw.gbs, bw.by_method_gbs[0],
                 bw.by_method_gbs[1], bw.by_method_gbs[2], bw.by_method_gbs[3]);
    if (t >= 2) std::fprintf(stderr, ", core-to-core handoff %.0f ns", m.core_to_core_ns[t].back());
    std::fprintf(stderr, "\n");
  }
  return m;
}

void remeasure_machine(const kernels::IsaChoice& isa, MachineFigures* m) {
  std::vector<int> threads;
  for (const auto& [t, g] : m->int8_gmacs) threads.push_back(t);
  std::fprintf(stderr, "machine: measuring again after the timed work\n");
  const MachineFigures again = measure_machine(isa, threads);
  for (const int t : threads) {
    m->int8_gmacs[t] = std::max(m->int8_gmacs[t], again.int8_gmacs.at(t));
    m->fp32_gmacs[t] = std::max(m->fp32_gmacs[t], again.fp32_gmacs.at(t));
    m->read_gbs_probes[t].push_back(again.read_gbs.at(t));
    if (again.core_to_core_ns.count(t) != 0) m->core_to_core_ns[t].push_back(again.core_to_core_ns.at(t).back());
    if (again.read_gbs.at(t) > m->read_gbs[t])
      m->read_gbs[t] = again.read_gbs.at(t), m->read_method[t] = again.read_method.at(t);
  }
}

void write_machine(const MachineFigures& m, core::JsonWriter* w) {
  w->begin_object("machine");
  w->str("cpu", m.cpu).integer("cpus", m.cpus).str("isa", kernels::isa_name(m.isa));
  w->str("isa_detected", kernels::isa_name(m.detected));
  w->str("int8_peak_instruction", m.int8_instruction).str("fp32_peak_instruction", m.fp32_instruction);
  w->begin_array("per_threads");
  for (const auto& [t, g] : m.int8_gmacs) {
    w->begin_object();
    w->integer("threads", t).num("int8_peak_gmacs", g).num("fp32_peak_gmacs", m.fp32_gmacs.at(t));
    w->num("dram_read_gbs", m.read_gbs.at(t));
    w->str("dram_read_method", m.read_method.count(t) != 0 ? m.read_method.at(t) : "");
    w->begin_array("dram_read_gbs_probes");
    if (m.read_gbs_probes.count(t) != 0) {
      for (const double probe : m.read_gbs_probes.at(t)) w->num(nullptr, probe);
    }
    w->end_array();
    if (m.core_to_core_ns.count(t) != 0) {
      w->begin_array("core_to_core_ns_probes");
      for (const double probe : m.core_to_core_ns.at(t)) w->num(nullptr, probe);
      w->end_array();
    }
    w->end_object();
  }
  w->end_array();
  w->end_object();
}

std::string machine_line(const MachineFigures& m) {
  std::string s = m.cpu + ", " + std::to_string(m.cpus) + " CPUs, ISA " + kernels::isa_name(m.isa) + ";";
  char b[160];
  for (const auto& [t, g] : m.int8_gmacs) {
    std::snprintf(b, sizeof b, " %d thread(s): int8 peak %.0f GMAC/s, fp32 peak %.0f GMAC/s, DRAM read %.1f GB/s", t, g,
                  m.fp32_gmacs.at(t), m.read_gbs.at(t));
    s += b;
    if (m.core_to_core_ns.count(t) != 0) {
      s += ", core-to-core handoff";
      const char* sep = " ";
      for (const double probe : m.core_to_core_ns.at(t)) {
        std::snprintf(b, sizeof b, "%s%.0f", sep, probe);
        s += b;
        sep = " / ";
      }
      s += " ns";
    }
    s += ";";
  }
  s.pop_back();
  return s;
}

}  // namespace pointact::bench
