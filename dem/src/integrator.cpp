#include "chutelab/dem/integrator.hpp"

#include <omp.h>

#include <array>
#include <cmath>

#include "chutelab/core/error.hpp"
#include "chutelab/dem/pair_scan.hpp"

namespace chutelab::dem {

Integrator::Integrator(const SystemConfig& config)
    : frame_(config.frame), periodic_(config.periodic), dt_(config.dt_s) {
  for (const Species& sp : config.species) {
    fixed_.push_back(sp.fixed ? 1 : 0);
    inv_mass_.push_back(sp.fixed ? 0.0 : 1.0 / sp.mass());
    inv_inertia_.push_back(sp.fixed ? 0.0 : 1.0 / sp.inertia());
  }
}

namespace {

// The arrays and constants of one integrator pass (System::advance), as plain pointers so
// that the loop vectorises.
struct AdvancePass {
  double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz;
  double *fx, *fy, *fz, *tx, *ty, *tz;            // zeroed once used for the next step's pass
  const double *inv_mass, *inv_inertia, *mobile;  // per particle: 1/m, 1/I, 0 if fixed else 1
  double inv_mass0, inv_inertia0, mobile0;        // the same when all particles are alike
  const double *x0, *y0, *z0;                     // positions at the last list rebuild
  double h, dt, gx, gy, gz;
  double kx, ky, kz, axis_z, omega2;  // e_up, the axis' z and Ω²
  double cv, sv, cw, sw;              // cos, sin of −Ω·dt and −Ω·dt/2
  bool rotating;
  std::array<double, 3> lo, hi, length;  // periodic axes: length 0 if not periodic
};

inline void rotate(double& x, double& y, double& z, double kx, double ky, double kz, double c,
                   double s) {
  // Rodrigues: c·v + s·(k × v) + (1 − c)(k·v)·k
  const double kv = (1.0 - c) * (kx * x + ky * y + kz * z);
  const double rx = c * x + s * (ky * z - kz * y) + kv * kx;
  const double ry = c * y + s * (kz * x - kx * z) + kv * ky;
  const double rz = c * z + s * (kx * y - ky * x) + kv * kz;
  x = rx;
  y = ry;
  z = rz;
}

inline double wrap(double c, double lo, double hi, double length) {
  if (length == 0.0 || (c >= lo && c < hi)) return c;
  return c - length * std::floor((c - lo) / length);
}

// One pass over particles [lo, hi) (memory traffic, not arithmetic, bounds it): the second half
// kick of the previous step (kFinish), the first half kick and drift of the next (kStart), the
// periodic wrap and the Verlet-skin check (kCheck). Fixed particles have 1/m = 1/I = 0 and no
// gravity (mobile = 0), and rest at zero velocity, so they need no branch.
//   second half:  v ← R(−Ω·dt)·v, ω ← R(−Ω·dt/2)·ω, then v += dt/2·a, ω += dt/2·α
//   first half:   v += dt/2·a, ω += dt/2·α, then v ← R(−Ω·dt)·v, ω ← R(−Ω·dt/2)·ω
// with a = F/m + g + Ω²(r − (r·e)e) (eq. 3.15) and α = T/I. Returns the largest squared
// displacement since the last list rebuild (kCheck). With kStart the forces and torques are zeroed
// once read, ready for the next force pass (their cache lines are here now). kUniform: one species
// for all.
template <bool kFinish, bool kStart, bool kCheck, bool kUniform, bool kRotating>
double advance_pass(const AdvancePass& pass, std::size_t lo, std::size_t hi) {
  // A local copy: the stores through its pointers cannot alias it, so GCC keeps its fields in
  // registers and vectorises the loop.
  const AdvancePass c = pass;
  double *x = c.x, *y = c.y, *z = c.z, *vx = c.vx, *vy = c.vy, *vz = c.vz;
  double *wx = c.wx, *wy = c.wy, *wz = c.wz;
  const double h = c.h, dt = c.dt;
  double moved2 = 0.0;
#pragma omp simd reduction(max : moved2)
  for (std::size_t i = lo; i < hi; ++i) {
    const double im = kUniform ? c.inv_mass0 : c.inv_mass[i];
    const double ii = kUniform ? c.inv_inertia0 : c.inv_inertia[i];
    const double mob = kUniform ? c.mobile0 : c.mobile[i];
    double ax = mob * c.gx + c.fx[i] * im, ay = mob * c.gy + c.fy[i] * im,
           az = mob * c.gz + c.fz[i] * im;
    if (kRotating) {  // centrifugal: Ω²(r − (r·e)e), r from the axis
      const double rx = x[i], ry = y[i], rz = z[i] - c.axis_z;
      const double re = rx * c.kx + ry * c.ky + rz * c.kz;
      ax += mob * (c.omega2 * (rx - re * c.kx));
      ay += mob * (c.omega2 * (ry - re * c.ky));
      az += mob * (c.omega2 * (rz - re * c.kz));
    }
    const double alx = c.tx[i] * ii, aly = c.ty[i] * ii, alz = c.tz[i] * ii;
    double ux = vx[i], uy = vy[i], uz = vz[i], ox = wx[i], oy = wy[i], oz = wz[i];
    if (kFinish) {
      if (kRotating) {
        rotate(ux, uy, uz, c.kx, c.ky, c.kz, c.cv, c.sv);
        rotate(ox, oy, oz, c.kx, c.ky, c.kz, c.cw, c.sw);
      }
      ux += h * ax;
      uy += h * ay;
      uz += h * az;
      ox += h * alx;
      oy += h * aly;
      oz += h * alz;
    }
    if (kStart) {
      ux += h * ax;
      uy += h * ay;
      uz += h * az;
      ox += h * alx;
      oy += h * aly;
      oz += h * alz;
      if (kRotating) {
        rotate(ux, uy, uz, c.kx, c.ky, c.kz, c.cv, c.sv);
        rotate(ox, oy, oz, c.kx, c.ky, c.kz, c.cw, c.sw);
      }
      const double px = wrap(x[i] + dt * ux, c.lo[0], c.hi[0], c.length[0]);
      const double py = wrap(y[i] + dt * uy, c.lo[1], c.hi[1], c.length[1]);
      const double pz = wrap(z[i] + dt * uz, c.lo[2], c.hi[2], c.length[2]);
      x[i] = px;
      y[i] = py;
      z[i] = pz;
      if (kCheck) {
        // A periodic wrap moves a particle by a box length without it having travelled.
        const double dx = min_image(c.length[0], px - c.x0[i]);
        const double dy = min_image(c.length[1], py - c.y0[i]);
        const double dz = min_image(c.length[2], pz - c.z0[i]);
        moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
      }
    }
    vx[i] = ux;
    vy[i] = uy;
    vz[i] = uz;
    wx[i] = ox;
    wy[i] = oy;
    wz[i] = oz;
    if (kStart) c.fx[i] = c.fy[i] = c.fz[i] = c.tx[i] = c.ty[i] = c.tz[i] = 0.0;
  }
  return moved2;
}

template <bool kFinish, bool kStart, bool kCheck, bool kUniform, bool kRotating>
double advance_parallel(const AdvancePass& c, const std::vector<std::size_t>& bounds) {
  double moved2 = 0.0;
  // Each thread the particles of its chunks in the force pass: their data stay in its caches.
  const int threads = static_cast<int>(bounds.size()) - 1;
#pragma omp parallel num_threads(threads) reduction(max : moved2)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    moved2 =
        advance_pass<kFinish, kStart, kCheck, kUniform, kRotating>(c, bounds[t], bounds[t + 1]);
  }
  return moved2;
}

template <bool kFinish, bool kStart, bool kCheck>
double advance_all(const AdvancePass& c, const std::vector<std::size_t>& bounds, bool uniform) {
  if (c.rotating) {
    return uniform ? advance_parallel<kFinish, kStart, kCheck, true, true>(c, bounds)
                   : advance_parallel<kFinish, kStart, kCheck, false, true>(c, bounds);
  }
  return uniform ? advance_parallel<kFinish, kStart, kCheck, true, false>(c, bounds)
                 : advance_parallel<kFinish, kStart, kCheck, false, false>(c, bounds);
}

}  // namespace

void Integrator::refresh(const ParticleData& p) {
  const std::size_t n = p.size();
  p_inv_mass_.resize(n);
  p_inv_inertia_.resize(n);
  p_mobile_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int s = p.species[i];
    p_inv_mass_[i] = inv_mass_[s];
    p_inv_inertia_[i] = inv_inertia_[s];
    p_mobile_[i] = fixed_[s] ? 0.0 : 1.0;
  }
}

double Integrator::advance(ParticleData& p, const NeighborLists& lists,
                           const std::vector<std::size_t>& bounds, bool finish_previous,
                           bool start_next) {
  AdvancePass c{};
  c.x = p.x.data();
  c.y = p.y.data();
  c.z = p.z.data();
  c.vx = p.vx.data();
  c.vy = p.vy.data();
  c.vz = p.vz.data();
  c.wx = p.wx.data();
  c.wy = p.wy.data();
  c.wz = p.wz.data();
  c.fx = p.fx.data();
  c.fy = p.fy.data();
  c.fz = p.fz.data();
  c.tx = p.tx.data();
  c.ty = p.ty.data();
  c.tz = p.tz.data();
  c.inv_mass = p_inv_mass_.data();
  c.inv_inertia = p_inv_inertia_.data();
  c.mobile = p_mobile_.data();
  const bool uniform = inv_mass_.size() == 1;
  c.inv_mass0 = inv_mass_[0];
  c.inv_inertia0 = inv_inertia_[0];
  c.mobile0 = fixed_[0] ? 0.0 : 1.0;
  c.x0 = lists.reference(0).data();
  c.y0 = lists.reference(1).data();
  c.z0 = lists.reference(2).data();
  c.h = 0.5 * dt_;
  c.dt = dt_;
  const Vec3 g = frame_.gravity(), k = frame_.e_up();
  c.gx = g.x;
  c.gy = g.y;
  c.gz = g.z;
  c.kx = k.x;
  c.ky = k.y;
  c.kz = k.z;
  c.axis_z = frame_.z_axis_m;
  const double omega = frame_.omega_rad_s;
  c.omega2 = omega * omega;
  c.rotating = omega != 0.0;
  c.cv = std::cos(-omega * c.dt);
  c.sv = std::sin(-omega * c.dt);
  c.cw = std::cos(-omega * c.h);
  c.sw = std::sin(-omega * c.h);
  for (int a = 0; a < 3; ++a) {
    const PeriodicAxis& pa = periodic_[a];
    c.lo[a] = pa.lo;
    c.hi[a] = pa.hi;
    c.length[a] = pa.enabled ? pa.length() : 0.0;
  }
  CHUTELAB_ASSERT(p_inv_mass_.size() == p.size());
  CHUTELAB_ASSERT(!start_next || lists.valid());  // the step rebuilds first
  if (!start_next) return advance_all<true, false, false>(c, bounds, uniform);
  return finish_previous ? advance_all<true, true, true>(c, bounds, uniform)
                         : advance_all<false, true, true>(c, bounds, uniform);
}

}  // namespace chutelab::dem
