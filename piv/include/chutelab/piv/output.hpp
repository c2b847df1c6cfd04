#pragma once
// PIV result files: the HDF5 layout of docs/formats.md and the CSV `x,y,u,v,flag` (px).

#include <filesystem>
#include <optional>
#include <span>
#include <string>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/enum_names.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/piv/sequence.hpp"

namespace chutelab::piv {

// Which way the flow runs in the image; the chute frame follows (DESIGN.md): z downstream,
// x = y × z to the left wall, y towards the camera above the base.
enum class Downstream { right, left };

// Pixel displacements → velocities in the chute frame: v = s·m_per_px/dt (eq. 2.4, with
// M = 1/m_per_px). Disabled unless both dt and scale are given.
struct PhysicalUnits {
  double dt_s = 0.0;         // time between frames A and B
  double m_per_px = 0.0;     // image scale
  double origin_x_px = 0.0;  // pixel where chute z = 0 …
  double origin_y_px = 0.0;  // … and x = 0 (the centreline)
  Downstream downstream = Downstream::right;
  // The chute's, when given: recorded with the velocities so that chutelab validate can refuse
  // a model of another chute.
  std::optional<double> inclination_rad, omega_rad_s;
  bool enabled() const { return dt_s > 0.0 && m_per_px > 0.0; }

  // Chute (z, x) of an image point, m.
  double z_m(double x_px) const;
  double x_m(double y_px) const;
  // Chute velocity components of a displacement, m/s.
  double vz(double u_px) const;
  double vx(double v_px) const;
};

// CSV of one field: header `x,y,u,v,flag`, x, y the window centre and u, v the displacement, px.
// u, v are `nan` where flag is 2. With sigma_u and sigma_v (px, one per node) two more columns
// `sigma_u,sigma_v` follow the five, `nan` where a vector has no uncertainty.
// Written into `out`; the caller commits it with the command's other outputs.
void write_piv_csv(AtomicTextFile& out, const VectorField2D& field,
                   std::span<const double> sigma_u = {}, std::span<const double> sigma_v = {});

// The time average as a field for the CSV: flag 0 where a valid vector was averaged, else 2.
VectorField2D average_as_field(const TimeAverage& average);

// uncertainty: the method the fields' σ come from; off writes no uncertainty/ group.
void write_piv_h5(H5Writer& out, const SequenceResult& result, const PhysicalUnits& units,
                  const std::string& parameters, UncertaintyMethod uncertainty);

}  // namespace chutelab::piv

template <>
struct chutelab::EnumNames<chutelab::piv::Downstream> {
  using E = chutelab::piv::Downstream;
  static constexpr std::array<std::pair<E, std::string_view>, 2> table{
      {{E::right, "right"}, {E::left, "left"}}};
};
