#pragma once
// Masks (§4.5): a static mask image of excluded pixels, and regions that run "dry" (bare base
// with stray particles), found from the local texture of the frames. Both become a pixel mask;
// a node whose window is more than half masked is masked, and the masked pixels of a partly
// masked window are left out of its correlation.

#include <cstdint>
#include <span>
#include <vector>

#include "chutelab/core/grid.hpp"
#include "chutelab/core/image.hpp"
#include "chutelab/piv/options.hpp"

namespace chutelab::piv {

// Pixel mask: one byte per pixel, nonzero = excluded.
using PixelMask = std::vector<std::uint8_t>;

// Nonzero pixels of a mask image (any type, first channel) are excluded.
PixelMask pixel_mask_from_image(const Image& mask);

// Local standard deviation of intensity over a box of side `window` around each pixel.
std::vector<float> local_texture(std::span<const float> image, int width, int height, int window);

// Pixels whose texture is below min_std_fraction · full_scale are dry.
PixelMask dry_pixels(std::span<const float> texture, double full_scale,
                     const DryMaskOptions& options);

// Union of two masks (either may be empty, meaning "nothing excluded").
PixelMask combine_masks(const PixelMask& a, const PixelMask& b);

// Per node: 1 if more than half of its window's pixels are masked.
std::vector<std::uint8_t> node_mask(const PixelMask& pixels, int width, const Grid2D& grid,
                                    int window);

}  // namespace chutelab::piv
