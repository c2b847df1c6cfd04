#pragma once
// Camera models in HDF5 files, one layout wherever a camera is stored (truth files of synth,
// CALIB.h5; docs/formats.md "Cameras"): GROUP/intrinsics, GROUP/cam_from_world_rotation,
// GROUP/cam_from_world_translation, image size as attributes of GROUP; a polynomial camera as
// GROUP/coefficients, GROUP/exponents, GROUP/centre, GROUP/scale.

#include <string>

#include "chutelab/core/camera.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/polynomial_camera.hpp"

namespace chutelab {

void write_pinhole_camera(H5Writer& out, const std::string& group, const PinholeCamera& camera);
PinholeCamera read_pinhole_camera(const H5Reader& in, const std::string& group);

void write_polynomial_camera(H5Writer& out, const std::string& group,
                             const PolynomialCamera& camera);
// The stored exponents must be the terms of the stored height order, in order.
PolynomialCamera read_polynomial_camera(const H5Reader& in, const std::string& group);

}  // namespace chutelab
