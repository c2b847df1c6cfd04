#include "chutelab/ptv/visibility.hpp"

#include <algorithm>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab::ptv {

void update_whole_tracer_flux(std::span<const Particles2D> detections, std::size_t cameras,
                              double quantile, std::vector<double>& whole) {
  CHUTELAB_ASSERT(cameras > 0 && detections.size() % cameras == 0 && whole.size() == cameras);
  CHUTELAB_ASSERT(quantile >= 0.0 && quantile <= 1.0);
  thread_local std::vector<float> flux;
  for (std::size_t c = 0; c < cameras; ++c) {
    flux.clear();
    for (std::size_t f = c; f < detections.size(); f += cameras) {
      const Particles2D& d = detections[f];
      // The images of a split blob are consecutive and share its index.
      for (std::size_t i = 0; i < d.size(); ++i) {
        const bool shared = (i > 0 && d.blob[i - 1] == d.blob[i]) ||
                            (i + 1 < d.size() && d.blob[i + 1] == d.blob[i]);
        if (!shared) flux.push_back(d.flux[i]);
      }
    }
    if (flux.size() < kMinWholeImages) continue;
    const auto k =
        static_cast<std::ptrdiff_t>(std::lround(quantile * static_cast<double>(flux.size() - 1)));
    std::nth_element(flux.begin(), flux.begin() + k, flux.end());
    whole[c] = flux[static_cast<std::size_t>(k)];
  }
}

double seen_fraction(const Particles3D& particles, std::size_t particle,
                     std::span<const Particles2D> images, std::span<const double> whole_flux) {
  const auto nc = static_cast<std::size_t>(particles.cameras);
  CHUTELAB_ASSERT(images.size() == nc && whole_flux.size() == nc);
  double least = 1.0;
  for (std::size_t c = 0; c < nc; ++c) {
    const std::int32_t i = particles.image[particle * nc + c];
    if (i < 0 || !(whole_flux[c] > 0.0)) continue;
    least = std::min(least, images[c].flux[static_cast<std::size_t>(i)] / whole_flux[c]);
  }
  return least;
}

std::size_t drop_partly_seen(Particles3D& particles, std::span<const Particles2D> images,
                             std::span<const double> whole_flux, double min_fraction) {
  const auto nc = static_cast<std::size_t>(particles.cameras);
  std::size_t kept = 0;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    if (seen_fraction(particles, p, images, whole_flux) < min_fraction) continue;
    particles.position[kept] = particles.position[p];
    particles.residual_px[kept] = particles.residual_px[p];
    std::copy_n(particles.image.begin() + static_cast<std::ptrdiff_t>(p * nc), nc,
                particles.image.begin() + static_cast<std::ptrdiff_t>(kept * nc));
    ++kept;
  }
  const std::size_t dropped = particles.size() - kept;
  particles.position.resize(kept);
  particles.residual_px.resize(kept);
  particles.image.resize(kept * nc);
  return dropped;
}

}  // namespace chutelab::ptv
