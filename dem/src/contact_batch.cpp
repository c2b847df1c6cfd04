#include "chutelab/dem/contact_batch.hpp"

#include <cmath>

namespace chutelab::dem {

namespace {

// The contact law of one vector lane: LinearSpringDashpot::evaluate's arithmetic with its
// branches as selects, so that the loops calling it vectorise. `on` is 1 for a contact and 0
// for a candidate found apart (which then gets no force and a zero spring).
struct LaneIn {
  double nx, ny, nz, overlap;  // unit normal from a towards b, δn
  double vx, vy, vz;           // eq. 3.4: v_rel
  double wrx, wry, wrz;        // eq. 3.13: ωa − ωb
  double ra, rb, rolling_radius;
  double kn, kt, eta_n, eta_t, mu, mu_r;
  double on;
};
struct LaneOut {
  double fx, fy, fz;     // on a
  double tax, tay, taz;  // on a
  double tbx, tby, tbz;  // on b
};

[[gnu::always_inline]] inline LaneOut lane_law(const LaneIn& c, double dt, double& sx, double& sy,
                                               double& sz) {
  const double nx = c.nx, ny = c.ny, nz = c.nz, on = c.on;
  // eq. 3.3
  const double vn = c.vx * nx + c.vy * ny + c.vz * nz;
  const double fn = on * (-c.kn * c.overlap - c.eta_n * vn);
  const double vtx = c.vx - vn * nx, vty = c.vy - vn * ny, vtz = c.vz - vn * nz;
  // The spring into the current tangent plane, its length kept (a zero spring stays zero).
  const double before2 = sx * sx + sy * sy + sz * sz;
  const double sn = sx * nx + sy * ny + sz * nz;
  double px = sx - sn * nx, py = sy - sn * ny, pz = sz - sn * nz;
  const double after2 = px * px + py * py + pz * pz;
  const double keep = before2 > 0.0 && after2 > 0.0 ? std::sqrt(before2 / after2) : 1.0;
  px = on * (keep * px + dt * vtx);  // eq. 3.5
  py = on * (keep * py + dt * vty);
  pz = on * (keep * pz + dt * vtz);
  const double kt = c.kt, eta_on = on * c.eta_t;
  double ftx = -kt * px - eta_on * vtx, fty = -kt * py - eta_on * vty,
         ftz = -kt * pz - eta_on * vtz;
  // eq. 3.6–3.7: Coulomb limit, the spring reset to the sliding length.
  const double fn_mag = std::abs(fn), limit = c.mu * fn_mag;
  const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
  const bool slides = ft2 > limit * limit;
  const double cut = slides ? limit / std::sqrt(ft2) : 1.0;
  ftx *= cut;
  fty *= cut;
  ftz *= cut;
  // 1/kt here rather than gathered: a gather used on one side of a select only becomes a
  // masked gather, which GCC does not vectorise. The same division as PairCoefficients'.
  const double inv_kt = 1.0 / kt;
  sx = slides ? -inv_kt * (ftx + eta_on * vtx) : px;
  sy = slides ? -inv_kt * (fty + eta_on * vty) : py;
  sz = slides ? -inv_kt * (ftz + eta_on * vtz) : pz;
  LaneOut out;
  out.fx = fn * nx + ftx;
  out.fy = fn * ny + fty;
  out.fz = fn * nz + ftz;
  const double armx = ny * ftz - nz * fty, army = nz * ftx - nx * ftz, armz = nx * fty - ny * ftx;
  // eq. 3.12–3.14: rolling resistance against ωa − ωb, on a; the opposite on b.
  const double w = std::sqrt(c.wrx * c.wrx + c.wry * c.wry + c.wrz * c.wrz);
  const double roll = c.mu_r > 0.0 && w > 0.0 ? -c.mu_r * c.rolling_radius * fn_mag / w : 0.0;
  out.tax = c.ra * armx + roll * c.wrx;
  out.tay = c.ra * army + roll * c.wry;
  out.taz = c.ra * armz + roll * c.wrz;
  out.tbx = c.rb * armx - roll * c.wrx;
  out.tby = c.rb * army - roll * c.wry;
  out.tbz = c.rb * armz - roll * c.wrz;
  return out;
}

[[gnu::always_inline]] inline void set_coefficients(LaneIn& in, const CoefficientTable& c,
                                                    int type) {
  in.kn = c.kn[type];
  in.kt = c.kt[type];
  in.eta_n = c.eta_n[type];
  in.eta_t = c.eta_t[type];
  in.mu = c.mu[type];
  in.mu_r = c.mu_r[type];
}

// With one species the coefficients and radii are the same for every lane: no gathers for
// them (they cost per element, like the motion's).
template <bool kOneSpecies>
int contact_batch_loop(ContactBatch& b, const ParticleMotion& m, const CoefficientTable& c,
                       double dt) {
  const int count = b.size;
  // Plain pointers into the batch: GCC does not vectorise accesses through the struct itself.
  const std::uint32_t *bi = b.i, *bj = b.j;
  const double *bd2 = b.d2, *bdx = b.dx, *bdy = b.dy, *bdz = b.dz;
  double *bsx = b.sx, *bsy = b.sy, *bsz = b.sz, *bfx = b.fx, *bfy = b.fy, *bfz = b.fz;
  double *btax = b.tax, *btay = b.tay, *btaz = b.taz, *btbx = b.tbx, *btby = b.tby, *btbz = b.tbz;
  const int S = c.species_count;
  int touching = 0;
#pragma omp simd reduction(+ : touching)
  for (int q = 0; q < count; ++q) {
    const std::uint32_t i = bi[q], j = bj[q];
    const int si = kOneSpecies ? 0 : m.species[i], sj = kOneSpecies ? 0 : m.species[j];
    const int t = si * S + sj;
    const double ri = c.radius[si], rj = c.radius[sj], rsum = ri + rj;
    // Candidates were found within twice the largest radius; those of smaller species may
    // still be apart.
    const bool touches = bd2[q] < rsum * rsum;
    touching += touches ? 1 : 0;
    const double dist = std::sqrt(bd2[q]), inv = 1.0 / dist;
    LaneIn in;
    in.nx = inv * bdx[q];
    in.ny = inv * bdy[q];
    in.nz = inv * bdz[q];
    in.overlap = rsum - dist;
    // eq. 3.4: v_rel = va − vb + (Ra·ωa + Rb·ωb) × n
    const double ax = ri * m.wx[i] + rj * m.wx[j], ay = ri * m.wy[i] + rj * m.wy[j],
                 az = ri * m.wz[i] + rj * m.wz[j];
    in.vx = m.vx[i] - m.vx[j] + (ay * in.nz - az * in.ny);
    in.vy = m.vy[i] - m.vy[j] + (az * in.nx - ax * in.nz);
    in.vz = m.vz[i] - m.vz[j] + (ax * in.ny - ay * in.nx);
    in.wrx = m.wx[i] - m.wx[j];
    in.wry = m.wy[i] - m.wy[j];
    in.wrz = m.wz[i] - m.wz[j];
    in.ra = ri;
    in.rb = rj;
    in.rolling_radius = ri * rj / rsum;
    set_coefficients(in, c, t);
    in.on = touches ? 1.0 : 0.0;
    const LaneOut out = lane_law(in, dt, bsx[q], bsy[q], bsz[q]);
    bfx[q] = out.fx;
    bfy[q] = out.fy;
    bfz[q] = out.fz;
    btax[q] = out.tax;
    btay[q] = out.tay;
    btaz[q] = out.taz;
    btbx[q] = out.tbx;
    btby[q] = out.tby;
    btbz[q] = out.tbz;
  }
  return touching;
}

template <bool kOneSpecies>
void wall_batch_loop(WallBatch& b, const ParticleMotion& m, const CoefficientTable& c, double dt) {
  const int count = b.size;
  const std::uint32_t* bi = b.i;
  const double *bnx = b.nx, *bny = b.ny, *bnz = b.nz, *bov = b.overlap;
  double *bsx = b.sx, *bsy = b.sy, *bsz = b.sz, *bfx = b.fx, *bfy = b.fy, *bfz = b.fz;
  double *btx = b.tx, *bty = b.ty, *btz = b.tz;
#pragma omp simd
  for (int q = 0; q < count; ++q) {
    const std::uint32_t i = bi[q];
    const int s = kOneSpecies ? 0 : m.species[i];
    const double r = c.radius[s];
    LaneIn in;
    in.nx = bnx[q];
    in.ny = bny[q];
    in.nz = bnz[q];
    in.overlap = bov[q];
    // eq. 3.4 with a wall at rest: v_rel = va + Ra·ωa × n
    in.vx = m.vx[i] + r * (m.wy[i] * in.nz - m.wz[i] * in.ny);
    in.vy = m.vy[i] + r * (m.wz[i] * in.nx - m.wx[i] * in.nz);
    in.vz = m.vz[i] + r * (m.wx[i] * in.ny - m.wy[i] * in.nx);
    in.wrx = m.wx[i];
    in.wry = m.wy[i];
    in.wrz = m.wz[i];
    in.ra = r;
    in.rb = r;
    in.rolling_radius = r;  // eq. 3.14 with Rb → ∞
    set_coefficients(in, c, s);
    in.on = 1.0;
    const LaneOut out = lane_law(in, dt, bsx[q], bsy[q], bsz[q]);
    bfx[q] = out.fx;
    bfy[q] = out.fy;
    bfz[q] = out.fz;
    btx[q] = out.tax;
    bty[q] = out.tay;
    btz[q] = out.taz;
  }
}

}  // namespace

int evaluate_contact_batch(ContactBatch& b, const ParticleMotion& m, const CoefficientTable& c,
                           double dt) {
  return c.species_count == 1 ? contact_batch_loop<true>(b, m, c, dt)
                              : contact_batch_loop<false>(b, m, c, dt);
}

void evaluate_wall_batch(WallBatch& b, const ParticleMotion& m, const CoefficientTable& c,
                         double dt) {
  if (c.species_count == 1) {
    wall_batch_loop<true>(b, m, c, dt);
  } else {
    wall_batch_loop<false>(b, m, c, dt);
  }
}

}  // namespace chutelab::dem
