#pragma once
// How much of a tracer the cameras see, from the flux of its images. In a dense bed most
// tracers are partly hidden by the beads around and above them. A camera then sees a patch of
// the tracer's surface, and the centre of its image is the centre of that patch. The three
// cameras look from nearly one direction, so they see nearly the same patch: triangulation
// places the particle on the patch, up to a radius from the tracer's centre, with a residual as
// small as a whole tracer's. On the DEM bed of examples/dem_ptv_bed.toml these are most of the
// reconstructions that lie more than d/2 from every tracer (docs/ptv.md, "Partly seen tracers").
// What tells them apart is how much of the tracer's light reaches the image: its flux against a
// whole tracer image's in the same camera.

#include <cstddef>
#include <span>
#include <vector>

#include "chutelab/ptv/correspond.hpp"
#include "chutelab/ptv/detect.hpp"

namespace chutelab::ptv {

// A whole tracer image's flux in each camera, carried from block to block of frames. A camera
// with at least kMinWholeImages images that had a blob to themselves (split ones share theirs
// by a fit) in this block, `detections` [frame × cameras], takes their `quantile`; another
// keeps its value from the blocks before (a sequence's last block may be a frame or two), 0 if
// none. A high quantile, because in a dense bed most images are of partly hidden tracers. One
// value for the whole field: cells of 64 px, for lighting that varies across it, scored worse
// on the DEM bed (4.6–6.0 % ghosts against 3.8 %), whose tracers cover a tenth of the field.
constexpr std::size_t kMinWholeImages = 30;
void update_whole_tracer_flux(std::span<const Particles2D> detections, std::size_t cameras,
                              double quantile, std::vector<double>& whole);

// The smallest fraction of a whole tracer's flux among a particle's images (1 where a camera's
// whole flux is unknown).
double seen_fraction(const Particles3D& particles, std::size_t particle,
                     std::span<const Particles2D> images, std::span<const double> whole_flux);

// Removes, in order, the particles that some camera sees less than `min_fraction` of; returns
// how many.
std::size_t drop_partly_seen(Particles3D& particles, std::span<const Particles2D> images,
                             std::span<const double> whole_flux, double min_fraction);

}  // namespace chutelab::ptv
