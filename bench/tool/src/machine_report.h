// The machine line every pointact-bench report carries: CPU, ISA path, threads, and the measured int8 and
// fp32 peaks and DRAM read bandwidth per thread count (the denominators of every floor).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "pointact/core/json_writer.h"
#include "pointact/kernels/isa.h"

namespace pointact::bench {

struct MachineFigures {
  std::string cpu;
  int cpus = 0;
  kernels::Isa isa = kernels::Isa::kScalar;
  kernels::Isa detected = kernels::Isa::kScalar;
  std::string int8_instruction, fp32_instruction;
  std::map<int, double> int8_gmacs, fp32_gmacs, read_gbs;  ///< per thread count: the best of every probe
  std::map<int, std::string> read_method;                  ///< the access pattern that gave read_gbs
  std::map<int, std::vector<double>> read_gbs_probes;      ///< each probe's figure, in order (before, after …)
  std::map<int, std::vector<double>> core_to_core_ns;  ///< thread counts ≥ 2: one line's one-way handoff, per probe
};

/// Measures the figures for each of `threads` (a few seconds per thread count).
MachineFigures measure_machine(const kernels::IsaChoice& isa, const std::vector<int>& threads);
/// Measures again (after the timed work) and keeps, per figure, the better of the two: a probe that
/// under-reads (another process, a cold clock) would inflate every floor and flatter every ratio.
void remeasure_machine(const kernels::IsaChoice& isa, MachineFigures* m);
void write_machine(const MachineFigures& m, core::JsonWriter* w);
/// One line for markdown and logs.
std::string machine_line(const MachineFigures& m);

}  // namespace pointact::bench
