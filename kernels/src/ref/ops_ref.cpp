#include "pointact/kernels/ops_ref.h"

#include <cmath>
#include <vector>

namespace pointact::kernels::ref {

void gemm_s8s8s32(const std::int8_t* a, const std::int8_t* w, int m, int n, int k, std::int64_t* c) {
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) {
      std::int64_t s = 0;
      for (int t = 0; t < k; ++t) s += static_cast<std::int64_t>(a[i * k + t]) * w[j * k + t];
      c[i * n + j] = s;
    }
  }
}

void linear(const double* x, const double* w, const double* bias, int m, int n, int k, double* y) {
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) {
      double s = bias != nullptr ? bias[j] : 0.0;
      for (int t = 0; t < k; ++t) s += x[i * k + t] * w[j * k + t];
      y[i * n + j] = s;
    }
  }
}

void activation(Activation act, double* x, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const double v = x[i];
    switch (act) {
      case Activation::kNone:
        break;
      case Activation::kRelu:
        x[i] = v > 0 ? v : 0;
        break;
      case Activation::kGeluTanh:
        x[i] = 0.5 * v * (1.0 + std::tanh(std::sqrt(2.0 / M_PI) * (v + 0.044715 * v * v * v)));
        break;
      case Activation::kSilu:
        x[i] = v / (1.0 + std::exp(-v));
        break;
    }
  }
}

void layer_norm(const double* x, int m, int n, const double* gamma, const double* beta, double eps, double* y) {
  for (int i = 0; i < m; ++i) {
    double mean = 0;
    for (int j = 0; j < n; ++j) mean += x[i * n + j];
    mean /= n;
    double var = 0;
    for (int j = 0; j < n; ++j) var += (x[i * n + j] - mean) * (x[i * n + j] - mean);
    var /= n;
    for (int j = 0; j < n; ++j) {
      double v = (x[i * n + j] - mean) / std::sqrt(var + eps);
      if (gamma != nullptr) v *= gamma[j];
      if (beta != nullptr) v += beta[j];
      y[i * n + j] = v;
    }
  }
}

void rms_norm(const double* x, int m, int n, double eps, double* y) {
  for (int i = 0; i < m; ++i) {
    double ms = 0;
    for (int j = 0; j < n; ++j) ms += x[i * n + j] * x[i * n + j];
    const double inv = 1.0 / std::sqrt(ms / n + eps);
    for (int j = 0; j < n; ++j) y[i * n + j] = x[i * n + j] * inv;
  }
}

void softmax(double* x, int m, int n) {
  for (int i = 0; i < m; ++i) {
    double mx = x[i * n];
    for (int j = 1; j < n; ++j) mx = std::fmax(mx, x[i * n + j]);
    double sum = 0;
    for (int j = 0; j < n; ++j) sum += (x[i * n + j] = std::exp(x[i * n + j] - mx));
    for (int j = 0; j < n; ++j) x[i * n + j] /= sum;
  }
}

void attention(const double* q, const double* k, const double* v, const std::uint8_t* key_mask, int nq, int nk,
               int heads, int head_dim, double scale, double* out) {
  const int width = heads * head_dim;
  std::vector<double> p(static_cast<std::size_t>(nk));
  for (int h = 0; h < heads; ++h) {
    for (int i = 0; i < nq; ++i) {
      double mx = -INFINITY;
      for (int t = 0; t < nk; ++t) {
        if (key_mask != nullptr && key_mask[t] == 0) continue;
        double s = 0;
        for (int d = 0; d < head_dim; ++d) s += q[i * width + h * head_dim + d] * k[t * width + h * head_dim + d];
        p[t] = s * scale;
        mx = std::fmax(mx, p[t]);
      }
      double sum = 0;
      for (int t = 0; t < nk; ++t) {
        const bool on = key_mask == nullptr || key_mask[t] != 0;
        p[t] = on ? std::exp(p[t] - mx) : 0.0;
        sum += p[t];
      }
      for (int d = 0; d < head_dim; ++d) {
        double o = 0;
        if (sum > 0) {
          for (int t = 0; t < nk; ++t) o += p[t] / sum * v[t * width + h * head_dim + d];
        }
        out[i * width + h * head_dim + d] = o;
      }
    }
  }
}

}  // namespace pointact::kernels::ref
