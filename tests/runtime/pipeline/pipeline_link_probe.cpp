// Links the pipeline library whole (see CMakeLists.txt): a test reads this binary's dynamic section
// and symbols to prove the pipeline pulls in no DDS.
#include "pointact/pipeline/pipeline.h"

int main() {
  // Reference the entry points so the linker keeps the objects behind them.
  pointact::pipeline::TickReport report;
  return pointact::pipeline::reason_name(0)[0] == 's' && !report.motion ? 0 : 1;
}
