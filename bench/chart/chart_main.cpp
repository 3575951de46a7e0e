// pointact-bench-chart: draws bench/compare.sh's comparison (compare.json) as a PNG bar chart, one group
// per (horizon, threads): pointact int8 (cold / warm K/V), its floor, pointact fp32, and PyTorch's fastest
// fp32 and int8 configurations, on a log scale so a 10x gap and a 10 % gap both stay readable.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

namespace {

struct Series {
  const char* key;
  const char* label;
  cv::Scalar bgr;
};

const Series kSeries[] = {
    {"pointact_int8_cold_p50_ms", "pointact int8 (K/V cold)", {60, 140, 40}},
    {"pointact_int8_warm_p50_ms", "pointact int8 (K/V warm)", {120, 200, 90}},
    {"floor_int8_cold_ms", "floor int8 (cold)", {150, 150, 150}},
    {"pointact_fp32_cold_p50_ms", "pointact fp32 (cold)", {200, 130, 40}},
    {"torch_fp32_best_p50_ms", "PyTorch fp32 (fastest)", {40, 40, 200}},
    {"torch_int8_best_p50_ms", "PyTorch int8 (fastest)", {60, 140, 240}},
};

}  // namespace

namespace {
int run(int argc, char** argv) {
  if (argc != 3 || std::string(argv[1]) == "--help") {
    std::fprintf(argc == 2 ? stdout : stderr, "Usage: pointact-bench-chart COMPARE.json OUT.png\n");
    return argc == 2 ? 0 : 2;
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(argv[1]);
  } catch (const YAML::Exception& e) {
    std::fprintf(stderr, "pointact-bench-chart: %s: %s\n", argv[1], e.what());
    return 1;
  }
  const YAML::Node rows = root["comparison"];
  if (!rows || !rows.IsSequence() || rows.size() == 0) {
    std::fprintf(stderr, "pointact-bench-chart: %s has no 'comparison' rows\n", argv[1]);
    return 1;
  }
  double lo = 1e30, hi = 0;
  for (const auto& r : rows) {
    for (const auto& s : kSeries) {
      if (r[s.key]) {
        const double v = r[s.key].as<double>();
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  if (!(hi > 0)) {
    std::fprintf(stderr, "pointact-bench-chart: no latencies in %s\n", argv[1]);
    return 1;
  }
  const double y0 = std::pow(10.0, std::floor(std::log10(lo))), y1 = std::pow(10.0, std::ceil(std::log10(hi)));
  const int n = static_cast<int>(rows.size()), ns = static_cast<int>(std::size(kSeries));
  const int left = 90, right = 30, top = 60, bottom = 120, bar = 16, gap = 30;
  const int plot_w = n * (ns * bar + gap), W = left + plot_w + right, Hpx = 520;
  cv::Mat img(Hpx, std::max(W, 760), CV_8UC3, cv::Scalar(255, 255, 255));
  const int plot_h = Hpx - top - bottom;
  auto ypix = [&](double v) {
    return top + plot_h -
           static_cast<int>(std::lround(plot_h * (std::log10(v) - std::log10(y0)) / (std::log10(y1) - std::log10(y0))));
  };
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  for (double v = y0; v <= y1 * 1.0001; v *= 10) {
    for (const double m : {1.0, 2.0, 5.0}) {
      const double t = v * m;
      if (t > y1 * 1.0001) break;
      const int y = ypix(t);
      cv::line(img, {left, y}, {left + plot_w, y}, m == 1.0 ? cv::Scalar(200, 200, 200) : cv::Scalar(235, 235, 235));
      char b[32];
      std::snprintf(b, sizeof b, "%g", t);
      cv::putText(img, b, {8, y + 4}, font, 0.4, {60, 60, 60}, 1, cv::LINE_AA);
    }
  }
  cv::putText(img, "chunk latency, ms (p50, log scale)", {8, top - 12}, font, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  const std::string machine =
      root["machine"]["cpu"].as<std::string>("") + ", ISA " + root["machine"]["isa"].as<std::string>("");
  cv::putText(img, "GR00T N1.6 head, full size, 122 VL tokens: " + machine, {8, 20}, font, 0.5, {0, 0, 0}, 1,
              cv::LINE_AA);
  for (int i = 0; i < n; ++i) {
    const auto& r = rows[i];
    const int x0 = left + gap / 2 + i * (ns * bar + gap);
    for (int s = 0; s < ns; ++s) {
      if (!r[kSeries[s].key]) continue;
      const double v = r[kSeries[s].key].as<double>();
      const int y = ypix(v);
      cv::rectangle(img, {x0 + s * bar, y}, {x0 + (s + 1) * bar - 2, top + plot_h}, kSeries[s].bgr, cv::FILLED);
    }
    char b[48];
    std::snprintf(b, sizeof b, "H%d, %dt", r["horizon"].as<int>(), r["threads"].as<int>());
    cv::putText(img, b, {x0, top + plot_h + 18}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  }
  for (int s = 0; s < ns; ++s) {
    const int x = 8 + (s % 3) * 250, y = Hpx - 70 + (s / 3) * 24;
    cv::rectangle(img, {x, y - 10}, {x + 14, y + 2}, kSeries[s].bgr, cv::FILLED);
    cv::putText(img, kSeries[s].label, {x + 20, y}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  }
  if (!cv::imwrite(argv[2], img)) {
    std::fprintf(stderr, "pointact-bench-chart: cannot write %s\n", argv[2]);
    return 1;
  }
  std::printf("wrote %s\n", argv[2]);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {  // yaml-cpp conversions, OpenCV: a message, never an abort
    std::fprintf(stderr, "pointact-bench-chart: %s\n", e.what());
    return 1;
  }
}
