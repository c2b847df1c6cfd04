#include "chutelab/ptv/detect.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "chutelab/ptv/blobs.hpp"

namespace chutelab::ptv {

void Particles2D::clear() {
  x.clear();
  y.clear();
  peak.clear();
  flux.clear();
  blob.clear();
}

void Particles2D::push_back(double px, double py, float peak_value, float flux_value,
                            std::int32_t blob_index) {
  x.push_back(static_cast<float>(px));
  y.push_back(static_cast<float>(py));
  peak.push_back(peak_value);
  flux.push_back(flux_value);
  blob.push_back(blob_index);
}

float robust_noise_sigma(const Image& signal) {
  const std::span<const float> s = signal.samples<float>();
  // Every 29th pixel (4500 of the rig's 131 072): a prime, so the sample is not a few columns.
  std::vector<float> a;
  a.reserve(s.size() / 29 + 1);
  for (std::size_t i = 0; i < s.size(); i += 29) a.push_back(std::abs(s[i]));
  if (a.empty()) return 0.0f;
  const auto mid = a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2);
  std::nth_element(a.begin(), mid, a.end());
  return 1.4826f * *mid;
}

Eigen::Vector2d gaussian3_centre(const Image& signal, int px, int py) {
  const int w = signal.width(), h = signal.height();
  const auto v = [&](int x, int y) {
    return static_cast<double>(signal.at<float>(std::clamp(x, 0, w - 1), std::clamp(y, 0, h - 1)));
  };
  const auto offset = [](double l, double c, double r, bool& ok) {
    if (l <= 0.0 || c <= 0.0 || r <= 0.0) {
      ok = false;
      return 0.0;
    }
    const double ll = std::log(l), lc = std::log(c), lr = std::log(r);
    const double den = 2.0 * (ll - 2.0 * lc + lr);
    if (!(den < 0.0)) {
      ok = false;
      return 0.0;
    }
    return std::clamp((ll - lr) / den, -0.5, 0.5);
  };
  bool ok = px > 0 && py > 0 && px < w - 1 && py < h - 1;
  const double c = v(px, py);
  const double dx = offset(v(px - 1, py), c, v(px + 1, py), ok);
  const double dy = offset(v(px, py - 1), c, v(px, py + 1), ok);
  if (ok) return {px + dx, py + dy};
  double sum = 0.0, sx = 0.0, sy = 0.0;
  for (int y = std::max(0, py - 1); y <= std::min(h - 1, py + 1); ++y) {
    for (int x = std::max(0, px - 1); x <= std::min(w - 1, px + 1); ++x) {
      const double q = std::max(0.0, v(x, y));
      sum += q;
      sx += q * x;
      sy += q * y;
    }
  }
  return sum > 0.0 ? Eigen::Vector2d(sx / sum, sy / sum) : Eigen::Vector2d(px, py);
}

namespace {

// exp(−(i − c)²/2s²) for i = 0 … n − 1, by the recurrence e(i ± 1) = e(i)·r(i), r(i ± 1) =
// r(i)·exp(−1/s²), outward from the pixel nearest c: four exponentials instead of n. Outward the
// values only shrink, so one that underflows to zero is zero in truth too.
void gaussian_profile(double c, double s, int n, double* out) {
  const double inv = 1.0 / (s * s), step = std::exp(-inv);
  // Clamped as a double: a far-off (or NaN) trial centre must not overflow the conversion.
  const double nearest = std::round(c);
  const int i0 = nearest > 0.0 ? static_cast<int>(std::min(nearest, n - 1.0)) : 0;
  const double d = i0 - c;
  out[i0] = std::exp(-0.5 * d * d * inv);
  double e = out[i0], r = std::exp(-(d + 0.5) * inv);  // e(i0 + 1)/e(i0)
  for (int i = i0 + 1; i < n; ++i, r *= step) out[i] = e *= r;
  e = out[i0];
  r = std::exp((d - 0.5) * inv);  // e(i0 − 1)/e(i0)
  for (int i = i0 - 1; i >= 0; --i, r *= step) out[i] = e *= r;
}

// The fit for K images: fixed sizes, so the per-pixel normal equations unroll.
template <int K>
bool fit_mixture(const Image& signal, int x0, int y0, int x1, int y1, MixtureFit& fit) {
  constexpr int np = 3 * K + 1;
  using Vec = Eigen::Matrix<double, np, 1>;
  using Mat = Eigen::Matrix<double, np, np>;
  Vec p;
  for (int j = 0; j < K; ++j)
    p.template segment<3>(3 * j) << fit.centres[j].x(), fit.centres[j].y(), fit.amplitudes[j];
  p[np - 1] = fit.sigma_px;
  // Cost, and (if asked) the normal equations JᵀJ, Jᵀr. A round Gaussian is separable,
  // exp(−r²/2s²) = ex(x)·ey(y), so each component needs one exponential per column and per row
  // of the box, not one per pixel. The Jacobian is stored a parameter per row, so each entry of
  // JᵀJ is one contiguous dot product over the box's pixels, which vectorises; accumulating
  // them pixel by pixel made every entry a load, an add and a store per pixel.
  const int bw = x1 - x0 + 1, bh = y1 - y0 + 1, m = bw * bh;
  const float* pixels = signal.samples<float>().data();  // raw: at() checks the type each call
  const std::ptrdiff_t stride = signal.width();
  thread_local std::vector<double> ex, ey, jac, res;
  ex.resize(static_cast<std::size_t>(K * bw));
  ey.resize(static_cast<std::size_t>(K * bh));
  jac.resize(static_cast<std::size_t>(np * m));
  res.resize(static_cast<std::size_t>(m));
  const auto row = [&](int u) {
    return Eigen::Map<const Eigen::VectorXd>(jac.data() + static_cast<std::ptrdiff_t>(u) * m, m);
  };
  Vec grad, trial_grad;
  Mat jtj, trial_jtj;
  // The cost at q, and with `normal` Jᵀr and JᵀJ at q into g_out and jtj_out.
  const auto evaluate = [&](const Vec& q, bool normal, Vec& g_out, Mat& jtj_out) {
    const double s = q[np - 1], inv = 1.0 / (s * s);
    for (int j = 0; j < K; ++j) {
      gaussian_profile(q[3 * j] - x0, s, bw, ex.data() + j * bw);
      gaussian_profile(q[3 * j + 1] - y0, s, bh, ey.data() + j * bh);
    }
    double* const jw = jac.data();
    double cost = 0.0;
    int i = 0;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x, ++i) {
        double model = 0.0, ds = 0.0;
        for (int j = 0; j < K; ++j) {
          const double a = q[3 * j + 2];
          const double e = ex[j * bw + (x - x0)] * ey[j * bh + (y - y0)];
          model += a * e;
          if (normal) {
            const double dx = x - q[3 * j], dy = y - q[3 * j + 1], ae = a * e * inv;
            jw[(3 * j) * m + i] = ae * dx;
            jw[(3 * j + 1) * m + i] = ae * dy;
            jw[(3 * j + 2) * m + i] = e;
            ds += ae * (dx * dx + dy * dy) / s;
          }
        }
        const double r = model - pixels[static_cast<std::ptrdiff_t>(y) * stride + x];
        cost += r * r;
        if (normal) {
          jw[(np - 1) * m + i] = ds;
          res[i] = r;
        }
      }
    }
    if (normal) {
      const Eigen::Map<const Eigen::VectorXd> r(res.data(), m);
      for (int v = 0; v < np; ++v) {
        g_out[v] = row(v).dot(r);
        for (int u = v; u < np; ++u) jtj_out(u, v) = jtj_out(v, u) = row(u).dot(row(v));
      }
    }
    return cost;
  };
  double cost = evaluate(p, true, grad, jtj), lambda = 1e-3;
  for (int it = 0; it < 20; ++it) {
    Mat d = jtj;
    d.diagonal() += lambda * (jtj.diagonal().array() + 1e-9).matrix();
    // JᵀJ + λ·diag is positive definite, unless rounding says otherwise at the smallest λ
    // for images on top of each other: then the damping grows, as for a step that fails.
    const Eigen::LLT<Mat> llt(d);
    const Vec step = llt.solve(-grad);
    const Vec q = p + step;
    if (llt.info() != Eigen::Success || !(q[np - 1] > 0.3 && q[np - 1] < 5.0)) {
      lambda *= 10.0;
      continue;
    }
    // Converged once no centre moves by a hundredth of a pixel, a fifth of the centre error
    // aimed at: a thousandth took 17 % more detection time and moved no score. A step that
    // will not be the last is evaluated with its normal equations at once (they are the next
    // iteration's if it is taken), which saves a pass over the box per step taken; a step
    // refused pays for them in vain, which is rare once the damping has settled.
    double moved = 0.0;
    for (int j = 0; j < K; ++j) moved = std::max(moved, step.template segment<2>(3 * j).norm());
    const bool last = moved < 1e-2;
    const double c = evaluate(q, !last, trial_grad, trial_jtj);
    if (c < cost) {
      p = q;
      cost = c;
      if (last) break;
      grad = trial_grad;
      jtj = trial_jtj;
      lambda = std::max(1e-7, lambda * 0.3);
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) break;
    }
  }
  for (int j = 0; j < K; ++j) {
    const double cx = p[3 * j], cy = p[3 * j + 1];
    if (!(cx >= x0 - 0.5 && cx <= x1 + 0.5 && cy >= y0 - 0.5 && cy <= y1 + 0.5) ||
        !(p[3 * j + 2] > 0.0))
      return false;
  }
  for (int j = 0; j < K; ++j) {
    fit.centres[j] = {p[3 * j], p[3 * j + 1]};
    fit.amplitudes[j] = p[3 * j + 2];
  }
  fit.sigma_px = p[np - 1];
  return true;
}

}  // namespace

bool fit_gaussian_mixture(const Image& signal, int x0, int y0, int x1, int y1, MixtureFit& fit) {
  CHUTELAB_ASSERT(signal.channels() == 1 && signal.type() == PixelType::f32);
  const int k = static_cast<int>(fit.centres.size());
  const int m = (x1 - x0 + 1) * (y1 - y0 + 1);
  if (k == 0 || m < 3 * k + 1 || k > kMaxMixture) return false;
  static_assert(kMaxMixture == 4, "one instance of fit_mixture per mixture size");
  switch (k) {
    case 1:
      return fit_mixture<1>(signal, x0, y0, x1, y1, fit);
    case 2:
      return fit_mixture<2>(signal, x0, y0, x1, y1, fit);
    case 3:
      return fit_mixture<3>(signal, x0, y0, x1, y1, fit);
    default:
      return fit_mixture<4>(signal, x0, y0, x1, y1, fit);
  }
}

namespace {

// A secondary maximum is a particle of its own only if the signal dips between it and the
// other: along the segment joining them the minimum is clearly below both (noise on the flank
// of one image makes maxima without a dip).
bool separated(const Image& s, const Eigen::Vector2i& a, const Eigen::Vector2i& b, float dip) {
  const float va = s.at<float>(a.x(), a.y()), vb = s.at<float>(b.x(), b.y());
  const int steps = 2 * std::max(std::abs(a.x() - b.x()), std::abs(a.y() - b.y()));
  float low = std::min(va, vb);
  for (int t = 1; t < steps; ++t) {
    const double f = static_cast<double>(t) / steps;
    const int x = static_cast<int>(std::lround(a.x() + f * (b.x() - a.x())));
    const int y = static_cast<int>(std::lround(a.y() + f * (b.y() - a.y())));
    low = std::min(low, s.at<float>(x, y));
  }
  return low < std::min(va, vb) - dip;
}

}  // namespace

Particles2D detect_particles(const Image& signal, const DetectionOptions& o, DetectionStats* stats,
                             float min_noise_sigma) {
  CHUTELAB_ASSERT(signal.channels() == 1 && signal.type() == PixelType::f32);
  const int w = signal.width(), h = signal.height();
  const float sigma = std::max(robust_noise_sigma(signal), min_noise_sigma);
  float threshold = static_cast<float>(o.threshold_sigma) * sigma;
  const float* px = signal.samples<float>().data();  // raw in the loops: at() checks the type
  if (o.min_peak_fraction > 0.0) {
    const std::span<const float> all = signal.samples<float>();
    const double max_value = all.empty() ? 0.0 : *std::max_element(all.begin(), all.end());
    threshold = std::max(threshold, static_cast<float>(o.min_peak_fraction * max_value));
  }
  // A frame with no signal at all (σ = 0) still needs a positive threshold.
  threshold = std::max(threshold, 1e-6f);
  thread_local Blobs blobs;
  label_blobs(signal, threshold, blobs);
  // Each pixel's blob (+1; 0: none), for the centroid's ring, which must leave out the pixels of
  // a neighbouring blob. Kept per thread and all zero between frames: written at the blobs'
  // runs, and cleared at them again on the way out, so the cost goes with the blobs.
  thread_local std::vector<std::int32_t> labels;
  labels.resize(static_cast<std::size_t>(w) * h);
  const auto paint = [&](bool clear) {
    for (std::size_t b = 0; b < blobs.size(); ++b) {
      for (const Blobs::Run& r : blobs.runs_of(b)) {
        std::int32_t* row = labels.data() + static_cast<std::ptrdiff_t>(r.y) * w;
        std::fill(row + r.x0, row + r.x1 + 1, clear ? 0 : static_cast<std::int32_t>(b) + 1);
      }
    }
  };
  paint(false);
  struct Unpaint {
    decltype(paint)& p;
    ~Unpaint() { p(true); }
  } unpaint{paint};
  // Sums over a blob and the ring of pixels around it that no other blob owns: the weights
  // (the signal clipped to [0, clip]) and their first moments, for the centroid, and the flux
  // (clipped at 0 only). The ring's noise adds about 0.4σ a pixel to the flux, proportionally
  // more to a faint image; the signed sum, without that, dropped more partly seen tracers at
  // --min-seen 0.5 and broke more tracks (the 400-frame run's 96.1 % of true tracks to 94.9 %).
  struct RingMoments {
    double sum = 0.0, sx = 0.0, sy = 0.0, flux = 0.0;
  };
  const auto ring_moments = [&](std::size_t bi, float clip) {
    const Blobs::Box& box = blobs.box[bi];
    const auto label = static_cast<std::int32_t>(bi) + 1;
    // Sums in locals: accumulated into the returned struct they went through memory at every
    // pixel, a store-to-load chain that was a third of detection's own time.
    double sum = 0.0, sx = 0.0, sy = 0.0, flux = 0.0;
    const double clip_d = clip;
    for (int y = std::max(0, box.y0 - 1); y <= std::min(h - 1, box.y1 + 1); ++y) {
      const std::int32_t* label_row = labels.data() + static_cast<std::ptrdiff_t>(y) * w;
      const float* row = px + static_cast<std::ptrdiff_t>(y) * w;
      double row_sum = 0.0;
      for (int x = std::max(0, box.x0 - 1); x <= std::min(w - 1, box.x1 + 1); ++x) {
        const std::int32_t l = label_row[x];
        if (l != 0 && l != label) continue;
        const double v = std::max(row[x], 0.0f), q = std::min(v, clip_d);
        row_sum += q;
        sx += q * x;
        flux += v;
      }
      sum += row_sum;
      sy += row_sum * y;
    }
    return RingMoments{sum, sx, sy, flux};
  };
  DetectionStats st;
  st.noise_sigma = sigma;
  st.threshold = threshold;
  Particles2D out;
  std::vector<Eigen::Vector2i> maxima;
  for (std::size_t bi = 0; bi < blobs.size(); ++bi) {
    const Blobs::Box& box = blobs.box[bi];
    const int label = static_cast<int>(bi) + 1;
    const int bx = box.x0, by = box.y0, bw = box.x1 - box.x0 + 1, bh = box.y1 - box.y0 + 1;
    const int area = box.area;
    ++st.blobs;
    if (area < o.min_area_px) {
      ++st.rejected_small;
      continue;
    }
    if (area > o.max_area_px) {
      ++st.rejected_large;
      continue;
    }
    maxima.clear();
    for (const Blobs::Run& r : blobs.runs_of(bi)) {
      const int y = r.y;
      for (int x = r.x0; x <= r.x1; ++x) {
        const float v = px[static_cast<std::ptrdiff_t>(y) * w + x];
        bool is_max = true;
        for (int dy = -1; dy <= 1 && is_max; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if ((dx || dy) && xx >= 0 && yy >= 0 && xx < w && yy < h) {
              const float q = px[static_cast<std::ptrdiff_t>(yy) * w + xx];
              // Ties go to the first pixel in scan order, so a flat top is one maximum.
              if (q > v || (q == v && (dy < 0 || (dy == 0 && dx < 0)))) {
                is_max = false;
                break;
              }
            }
          }
        }
        if (is_max) maxima.push_back({x, y});
      }
    }
    std::sort(maxima.begin(), maxima.end(), [&](const auto& a, const auto& b) {
      return signal.at<float>(a.x(), a.y()) > signal.at<float>(b.x(), b.y());
    });
    // Keep the brightest maximum, and each other one that is separated from all kept ones.
    std::vector<Eigen::Vector2i> kept;
    for (const auto& m : maxima) {
      bool own = true;
      for (const auto& k : kept) own = own && separated(signal, k, m, 2.0f * sigma);
      if (own && (o.split_overlaps || kept.empty())) kept.push_back(m);
    }
    const auto blob_index = static_cast<std::int32_t>(label - 1);
    // One image is centred by the estimator asked for; `fit` and split blobs by the mixture.
    if (kept.size() == 1 && o.centre != CentreKind::fit) {
      const Eigen::Vector2i& m = kept.front();
      const float clip =
          o.centre == CentreKind::silhouette
              ? static_cast<float>(o.silhouette_clip) * signal.at<float>(m.x(), m.y())
              : std::numeric_limits<float>::infinity();
      const RingMoments ring = ring_moments(bi, clip);
      Eigen::Vector2d c;
      if (o.centre == CentreKind::gaussian3) {
        c = gaussian3_centre(signal, m.x(), m.y());
      } else if (ring.sum > 0.0) {
        // Intensity-weighted centroid over the blob and the ring of pixels around it (which the
        // threshold cut off: without them the centre locks towards the brightest pixel); the
        // silhouette variant clips the weights, flattening the shading of a lit bead.
        c = {ring.sx / ring.sum, ring.sy / ring.sum};
      } else {  // nothing positive (a threshold at or below zero): the blob's own centre
        double cx = 0.0, cy = 0.0;
        for (const Blobs::Run& r : blobs.runs_of(bi)) {
          cx += 0.5 * (r.x0 + r.x1) * (r.x1 - r.x0 + 1);
          cy += static_cast<double>(r.y) * (r.x1 - r.x0 + 1);
        }
        c = {cx / area, cy / area};
      }
      out.push_back(c.x(), c.y(), signal.at<float>(m.x(), m.y()), static_cast<float>(ring.flux),
                    blob_index);
      continue;
    }
    if (kept.size() > 1) ++st.split_blobs;
    MixtureFit fit;
    for (const auto& m : kept) {
      fit.centres.push_back(gaussian3_centre(signal, m.x(), m.y()));
      fit.amplitudes.push_back(signal.at<float>(m.x(), m.y()));
    }
    const int x0 = std::max(0, bx - 1), y0 = std::max(0, by - 1);
    const int x1 = std::min(w - 1, bx + bw), y1 = std::min(h - 1, by + bh);
    fit_gaussian_mixture(signal, x0, y0, x1, y1, fit);
    // The blob's flux shared by the fitted amplitudes: with one shared width, each Gaussian's
    // integral is its amplitude times the same factor.
    const double flux = ring_moments(bi, std::numeric_limits<float>::infinity()).flux;
    double amplitudes = 0.0;
    for (const double a : fit.amplitudes) amplitudes += std::max(0.0, a);
    for (std::size_t j = 0; j < kept.size(); ++j) {
      const double share = amplitudes > 0.0 ? std::max(0.0, fit.amplitudes[j]) / amplitudes
                                            : 1.0 / static_cast<double>(kept.size());
      out.push_back(fit.centres[j].x(), fit.centres[j].y(),
                    signal.at<float>(kept[j].x(), kept[j].y()), static_cast<float>(share * flux),
                    blob_index);
    }
  }
  if (stats) *stats = st;
  return out;
}

}  // namespace chutelab::ptv
