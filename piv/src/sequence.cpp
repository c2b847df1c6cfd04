#include "chutelab/piv/sequence.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "chutelab/core/error.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/core/parallel.hpp"
#include "chutelab/core/progress.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/piv/preprocess.hpp"
#include "chutelab/piv/status.hpp"

namespace chutelab::piv {

std::optional<Pairing> pairing_from_string(const std::string& text) {
  if (text == "ab") return Pairing{Pairing::Kind::ab, 1};
  if (text == "consecutive") return Pairing{Pairing::Kind::consecutive, 1};
  if (text.rfind("skip:", 0) == 0) {
    const std::string n = text.substr(5);
    if (n.empty() || n.size() > 6 || n.find_first_not_of("0123456789") != std::string::npos) {
      return std::nullopt;
    }
    const int skip = std::stoi(n);
    if (skip < 1) return std::nullopt;
    return Pairing{Pairing::Kind::skip, skip};
  }
  return std::nullopt;
}

std::string to_string(const Pairing& p) {
  switch (p.kind) {
    case Pairing::Kind::ab:
      return "ab";
    case Pairing::Kind::consecutive:
      return "consecutive";
    case Pairing::Kind::skip:
      return "skip:" + std::to_string(p.skip);
  }
  return "?";
}

std::vector<std::pair<std::size_t, std::size_t>> make_pairs(std::size_t frames,
                                                            const Pairing& pairing) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  const std::size_t gap =
      pairing.kind == Pairing::Kind::skip ? static_cast<std::size_t>(pairing.skip) : 1;
  const std::size_t stride = pairing.kind == Pairing::Kind::ab ? 2 : 1;
  for (std::size_t a = 0; a + gap < frames; a += stride) pairs.emplace_back(a, a + gap);
  return pairs;
}

namespace {

// TimeAverage's uncertainty of the mean at every node, from the valid vectors in pair order.
void mean_uncertainty(const std::vector<PivField>& fields, TimeAverage& avg) {
  const std::size_t n = avg.grid.size();
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  avg.sigma_mean_u.assign(n, nan);
  avg.sigma_mean_v.assign(n, nan);
  avg.effective_samples.assign(n, 0.0);
  std::vector<double> us, vs;
  for (std::size_t k = 0; k < n; ++k) {
    us.clear();
    vs.clear();
    double su2 = 0.0, sv2 = 0.0;
    std::size_t with_sigma = 0;
    for (const PivField& f : fields) {
      if (!is_valid(f.field.status[k])) continue;
      us.push_back(f.field.u[k]);
      vs.push_back(f.field.v[k]);
      if (k < f.sigma_u.size() && std::isfinite(f.sigma_u[k]) && std::isfinite(f.sigma_v[k])) {
        su2 += static_cast<double>(f.sigma_u[k]) * f.sigma_u[k];
        sv2 += static_cast<double>(f.sigma_v[k]) * f.sigma_v[k];
        ++with_sigma;
      }
    }
    if (us.empty()) continue;
    const double neff = std::min(effective_sample_count(us), effective_sample_count(vs));
    avg.effective_samples[k] = neff;
    const double own_u = with_sigma ? su2 / static_cast<double>(with_sigma) : nan;
    const double own_v = with_sigma ? sv2 / static_cast<double>(with_sigma) : nan;
    if (us.size() == 1) {
      avg.sigma_mean_u[k] = std::sqrt(own_u);
      avg.sigma_mean_v[k] = std::sqrt(own_v);
      continue;
    }
    // A NaN own variance (uncertainty off) leaves the sample variance alone.
    const auto larger = [](double sample, double own) {
      return std::isnan(own) ? sample : std::max(sample, own);
    };
    avg.sigma_mean_u[k] = std::sqrt(larger(avg.std_u[k] * avg.std_u[k], own_u) / neff);
    avg.sigma_mean_v[k] = std::sqrt(larger(avg.std_v[k] * avg.std_v[k], own_v) / neff);
  }
}

}  // namespace

TimeAverage time_average(const std::vector<PivField>& fields) {
  TimeAverage avg;
  if (fields.empty()) return avg;
  avg.grid = fields.front().field.grid;
  const std::size_t n = avg.grid.size();
  std::vector<double> su(n, 0.0), sv(n, 0.0), suu(n, 0.0), svv(n, 0.0);
  avg.count.assign(n, 0);
  for (const PivField& f : fields) {
    for (std::size_t k = 0; k < n; ++k) {
      if (!is_valid(f.field.status[k])) continue;
      su[k] += f.field.u[k];
      sv[k] += f.field.v[k];
      ++avg.count[k];
    }
  }
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  avg.mean_u.assign(n, nan);
  avg.mean_v.assign(n, nan);
  for (std::size_t k = 0; k < n; ++k) {
    if (avg.count[k] == 0) continue;
    avg.mean_u[k] = su[k] / avg.count[k];
    avg.mean_v[k] = sv[k] / avg.count[k];
  }
  // Second pass about the mean: no cancellation for large means and small fluctuations.
  for (const PivField& f : fields) {
    for (std::size_t k = 0; k < n; ++k) {
      if (!is_valid(f.field.status[k])) continue;
      suu[k] += (f.field.u[k] - avg.mean_u[k]) * (f.field.u[k] - avg.mean_u[k]);
      svv[k] += (f.field.v[k] - avg.mean_v[k]) * (f.field.v[k] - avg.mean_v[k]);
    }
  }
  avg.std_u.assign(n, nan);
  avg.std_v.assign(n, nan);
  for (std::size_t k = 0; k < n; ++k) {
    if (avg.count[k] < 2) continue;
    avg.std_u[k] = std::sqrt(suu[k] / (avg.count[k] - 1));
    avg.std_v[k] = std::sqrt(svv[k] / (avg.count[k] - 1));
  }
  mean_uncertainty(fields, avg);
  return avg;
}

double effective_sample_count(std::span<const double> x) {
  const std::size_t n = x.size();
  if (n < 3) return static_cast<double>(n);
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(n);
  double c0 = 0.0;
  for (double v : x) c0 += (v - mean) * (v - mean);
  if (!(c0 > 0.0)) return static_cast<double>(n);
  double sum = 0.0;
  for (std::size_t lag = 1; lag < n / 2; ++lag) {
    double c = 0.0;
    for (std::size_t i = 0; i + lag < n; ++i) c += (x[i] - mean) * (x[i + lag] - mean);
    const double rho = c / c0;
    if (!(rho > 0.0)) break;
    sum += rho;
  }
  return std::clamp(static_cast<double>(n) / (1.0 + 2.0 * sum), 1.0, static_cast<double>(n));
}

namespace {

void gray_samples(const Image& image, std::vector<float>& out) {
  out.resize(static_cast<std::size_t>(image.width()) * static_cast<std::size_t>(image.height()));
  to_gray_f32(image, out);
}

// The frames the first pass decodes, kept as read (8 or 16 bit) so that each frame is decoded
// once: decoding is a tenth of a pair's time. Frames are kept in the order the pairs use them,
// up to kFrameCacheBytes; the rest are read again. Each slot is written by one thread, before
// any is read.
class FrameCache {
 public:
  static constexpr std::size_t kFrameCacheBytes = std::size_t{1} << 30;

  FrameCache(const ImageSequence& seq, const std::vector<std::size_t>& used_frames)
      : seq_(seq), slots_(seq.size()), cacheable_(seq.size(), false) {
    const std::size_t frame_bytes =
        static_cast<std::size_t>(seq.width()) * static_cast<std::size_t>(seq.height()) *
        static_cast<std::size_t>(seq.channels()) * bytes_per_sample(seq.type());
    std::size_t kept = 0;
    for (std::size_t f : used_frames) {
      if (cacheable_[f] || kept + frame_bytes > kFrameCacheBytes) continue;
      cacheable_[f] = true;
      kept += frame_bytes;
    }
  }

  // The frame as gray samples, decoding it (and keeping it if it may be kept) when not held.
  void gray(std::size_t frame, std::vector<float>& out) {
    if (slots_[frame]) return gray_samples(*slots_[frame], out);
    Image image = seq_.read(frame);
    gray_samples(image, out);
    if (cacheable_[frame]) slots_[frame] = std::move(image);
  }

  // Reading only: for the pair loop, where two threads may want the same frame.
  void gray(std::size_t frame, std::vector<float>& out) const {
    if (slots_[frame]) return gray_samples(*slots_[frame], out);
    gray_samples(seq_.read(frame), out);
  }

 private:
  const ImageSequence& seq_;
  std::vector<std::optional<Image>> slots_;
  std::vector<bool> cacheable_;
};

// What a first pass over the frames provides: the background and the mean local texture.
struct SequenceStatistics {
  std::vector<float> background;
  std::vector<float> texture;
};

SequenceStatistics sequence_statistics(FrameCache& cache, int w, int h, const PivOptions& options,
                                       const std::vector<std::size_t>& frames) {
  SequenceStatistics stats;
  const bool need_background = options.preprocess.background != Background::off;
  const bool need_texture = options.dry_mask.mode == DryMask::sequence;
  if (!need_background && !need_texture) return stats;
  const int window = options.passes.back().window;
  const int threads = thread_count();
  std::vector<BackgroundAccumulator> backgrounds(
      static_cast<std::size_t>(threads),
      BackgroundAccumulator(w, h, options.preprocess.background == Background::mean));
  std::vector<BackgroundAccumulator> textures(static_cast<std::size_t>(threads),
                                              BackgroundAccumulator(w, h, true));
  // Each frame once: a frame in two pairs (consecutive pairing) is counted once in the
  // background, and no two threads decode it into the same slot.
  std::vector<std::size_t> distinct = frames;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<std::vector<float>> frame_of(static_cast<std::size_t>(threads));
  FirstError errors;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t k = 0; k < distinct.size(); ++k) {
    errors.run(k, [&] {
      const int t = omp_get_thread_num();
      std::vector<float>& frame = frame_of[static_cast<std::size_t>(t)];
      cache.gray(distinct[k], frame);
      if (need_background) backgrounds[t].add(frame);
      if (need_texture) textures[t].add(local_texture(frame, w, h, window));
    });
  }
  errors.rethrow();
  for (int t = 1; t < threads; ++t) {  // fixed order: the result depends only on thread count
    backgrounds[0].merge(backgrounds[t]);
    textures[0].merge(textures[t]);
  }
  if (need_background) stats.background = backgrounds[0].background();
  if (need_texture) stats.texture = textures[0].background();
  return stats;
}

}  // namespace

SequenceResult process_sequence(const ImageSequence& seq, const PivOptions& options,
                                const SequenceOptions& so, const PixelMask& static_mask,
                                Progress* progress) {
  SequenceResult result;
  auto all = make_pairs(seq.size(), so.pairing);
  if (so.first_pair >= all.size()) {
    throw FieldUserError({"sequence_options.first_pair",
                          "the sequence has " + std::to_string(seq.size()) +
                              " frames, which make " + std::to_string(all.size()) +
                              " pairs with pairing " + to_string(so.pairing) +
                              "; none left from pair " + std::to_string(so.first_pair)});
  }
  const std::size_t end =
      so.max_pairs == 0 ? all.size() : std::min(all.size(), so.first_pair + so.max_pairs);
  result.frames.assign(all.begin() + static_cast<std::ptrdiff_t>(so.first_pair),
                       all.begin() + static_cast<std::ptrdiff_t>(end));

  const int w = seq.width(), h = seq.height();
  PivProcessor piv(options, w, h);
  piv.set_static_mask(static_mask);

  std::vector<std::size_t> used_frames;
  for (const auto& [a, b] : result.frames) {
    used_frames.push_back(a);
    used_frames.push_back(b);
  }
  FrameCache cache(seq, used_frames);
  const SequenceStatistics stats = sequence_statistics(cache, w, h, options, used_frames);
  const FrameCache& frames = cache;
  std::vector<float> first;
  frames.gray(result.frames.front().first, first);
  const double scale = intensity_scale(first);
  PixelMask sequence_dry;
  if (options.dry_mask.mode == DryMask::sequence) {
    sequence_dry = dry_pixels(stats.texture, scale, options.dry_mask);
  }

  const auto load = [&](std::size_t k, std::vector<float>& a, std::vector<float>& b) {
    frames.gray(result.frames[k].first, a);
    frames.gray(result.frames[k].second, b);
    preprocess_frame(a, w, h, options.preprocess, stats.background);
    preprocess_frame(b, w, h, options.preprocess, stats.background);
  };
  const auto pair_dry = [&](const std::vector<float>& a, const std::vector<float>& b) {
    // A region is dry in a pair when it is dry in both frames' mean texture.
    std::vector<float> ta = local_texture(a, w, h, options.passes.back().window);
    const std::vector<float> tb = local_texture(b, w, h, options.passes.back().window);
    for (std::size_t k = 0; k < ta.size(); ++k) ta[k] = 0.5f * (ta[k] + tb[k]);
    return dry_pixels(ta, scale, options.dry_mask);
  };

  if (so.ensemble) {
    result.ensemble = piv.process_ensemble(result.frames.size(), load, sequence_dry, progress);
    result.average = time_average({*result.ensemble});
    return result;
  }

  result.pairs.resize(result.frames.size());
  const int threads = thread_count();
  FirstError errors;
#pragma omp parallel num_threads(threads)
  {
    PivWorkspace ws = piv.make_workspace();
    std::vector<float> a, b;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t k = 0; k < result.frames.size(); ++k) {
      errors.run(k, [&] {
        load(k, a, b);
        const PixelMask dry =
            options.dry_mask.mode == DryMask::pair ? pair_dry(a, b) : sequence_dry;
        result.pairs[k] = piv.process_pair(a, b, dry, ws);
        if (progress) progress->advance();
      });
    }
  }
  errors.rethrow();
  result.average = time_average(result.pairs);
  return result;
}

}  // namespace chutelab::piv
