#include "chutelab/dem/contact_batch.hpp"

#include <cmath>

namespace chutelab::dem {

namespace {

// The arithmetic of LinearSpringDashpot::evaluate with its branches as selects, so that GCC
// vectorises the loop (gathers for the particles' motion and the coefficients). With one
// species the coefficients and radii are the same for every lane: no gathers for them (they
// cost per element, like the motion's).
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
    // still be apart: everything of theirs is multiplied by 0 below.
    const bool touches = bd2[q] < rsum * rsum;
    touching += touches ? 1 : 0;
    const double on = touches ? 1.0 : 0.0;
    const double dist = std::sqrt(bd2[q]), inv = 1.0 / dist;
    const double nx = inv * bdx[q], ny = inv * bdy[q], nz = inv * bdz[q];
    const double overlap = rsum - dist;
    // eq. 3.4: v_rel = va − vb + (Ra·ωa + Rb·ωb) × n
    const double ax = ri * m.wx[i] + rj * m.wx[j], ay = ri * m.wy[i] + rj * m.wy[j],
                 az = ri * m.wz[i] + rj * m.wz[j];
    const double vx = m.vx[i] - m.vx[j] + (ay * nz - az * ny);
    const double vy = m.vy[i] - m.vy[j] + (az * nx - ax * nz);
    const double vz = m.vz[i] - m.vz[j] + (ax * ny - ay * nx);
    // eq. 3.3
    const double vn = vx * nx + vy * ny + vz * nz;
    const double fn = on * (-c.kn[t] * overlap - c.eta_n[t] * vn);
    const double vtx = vx - vn * nx, vty = vy - vn * ny, vtz = vz - vn * nz;
    // The spring into the current tangent plane, its length kept (a zero spring stays zero).
    double sx = bsx[q], sy = bsy[q], sz = bsz[q];
    const double before2 = sx * sx + sy * sy + sz * sz;
    const double sn = sx * nx + sy * ny + sz * nz;
    sx -= sn * nx;
    sy -= sn * ny;
    sz -= sn * nz;
    const double after2 = sx * sx + sy * sy + sz * sz;
    const double keep = before2 > 0.0 && after2 > 0.0 ? std::sqrt(before2 / after2) : 1.0;
    sx = on * (keep * sx + dt * vtx);  // eq. 3.5
    sy = on * (keep * sy + dt * vty);
    sz = on * (keep * sz + dt * vtz);
    const double kt = c.kt[t], eta_t = c.eta_t[t];
    const double eta_on = on * eta_t;
    double ftx = -kt * sx - eta_on * vtx, fty = -kt * sy - eta_on * vty,
           ftz = -kt * sz - eta_on * vtz;
    // eq. 3.6–3.7: Coulomb limit, the spring reset to the sliding length.
    const double fn_mag = std::abs(fn), limit = c.mu[t] * fn_mag;
    const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
    const bool slides = ft2 > limit * limit;
    const double cut = slides ? limit / std::sqrt(ft2) : 1.0;
    ftx *= cut;
    fty *= cut;
    ftz *= cut;
    // 1/kt here rather than gathered: a gather used on one side of a select only becomes a
    // masked gather, which GCC does not vectorise. The same division as PairCoefficients'.
    const double inv_kt = 1.0 / kt;
    bsx[q] = slides ? -inv_kt * (ftx + eta_on * vtx) : sx;
    bsy[q] = slides ? -inv_kt * (fty + eta_on * vty) : sy;
    bsz[q] = slides ? -inv_kt * (ftz + eta_on * vtz) : sz;
    bfx[q] = fn * nx + ftx;
    bfy[q] = fn * ny + fty;
    bfz[q] = fn * nz + ftz;
    const double armx = ny * ftz - nz * fty, army = nz * ftx - nx * ftz, armz = nx * fty - ny * ftx;
    // eq. 3.12–3.14: rolling resistance against ωa − ωb, on a; the opposite on b.
    const double wrx = m.wx[i] - m.wx[j], wry = m.wy[i] - m.wy[j], wrz = m.wz[i] - m.wz[j];
    const double w = std::sqrt(wrx * wrx + wry * wry + wrz * wrz);
    const double mu_r = c.mu_r[t];
    const double roll = mu_r > 0.0 && w > 0.0 ? -mu_r * (ri * rj / rsum) * fn_mag / w : 0.0;
    btax[q] = ri * armx + roll * wrx;
    btay[q] = ri * army + roll * wry;
    btaz[q] = ri * armz + roll * wrz;
    btbx[q] = rj * armx - roll * wrx;
    btby[q] = rj * army - roll * wry;
    btbz[q] = rj * armz - roll * wrz;
  }
  return touching;
}

}  // namespace

int evaluate_contact_batch(ContactBatch& b, const ParticleMotion& m, const CoefficientTable& c,
                           double dt) {
  return c.species_count == 1 ? contact_batch_loop<true>(b, m, c, dt)
                              : contact_batch_loop<false>(b, m, c, dt);
}

}  // namespace chutelab::dem
