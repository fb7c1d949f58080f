#include "dem/wall_forces.hpp"

#include <omp.h>

#include <algorithm>

#include "dem/simd_lanes.hpp"

namespace millsim {

namespace hn = simd::hn;

namespace {

using simd::D;
using simd::gather;
using simd::max_lanes;
using simd::V;
using simd::VectorLanes;

// The particle arrays the stage reads and writes.
struct View {
  const double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *radius, *mass;
  double *fx, *fy, *fz, *tx, *ty, *tz;
};

// The class whose reaction torque a part's contacts add to: parts are numbered shell, ends,
// bars from lifter_first, liners from liner_first, planes from plane_first.
int torque_class(int part, int liner_first, int plane_first) {
  if (part == shell_part) return torque_shell;
  if (part < lifter_first) return torque_ends;
  if (part < liner_first) return torque_lifters;
  return part < plane_first ? torque_liner_first + (part - liner_first) : torque_untracked;
}

// Room for one candidate's WallHits, left uninitialised (a WallHit's vectors would otherwise
// be zeroed for every candidate that may touch a wall).
union HitBuffer {
  WallHit hit[max_wall_hits];
  HitBuffer() {}
};

// Pass 1: the hits of candidates [c_begin, c_end) with every wall part, matched to their
// history slots, into `hits`. The only pass that knows the walls.
//
// A candidate keeps at most max_wall_hits hits: the parts are asked in order (shell, ends,
// bars, liners, planes), each given the room the earlier ones left; a liner with more
// contacts than its room keeps the deepest (Liner::contacts), and the rest of that step's
// contacts are dropped. Slots are matched by part: the k-th hit of a part continues the
// part's k-th held slot (in slot order). A liner can have several contacts with one ball (a
// concave corner of one mesh); their springs are carried in the order Liner::contacts lists
// them, not by point (match_contact_history would need last step's points, which the slots
// do not keep).
void find_hits(const View& v, WallContacts& walls, std::size_t c_begin, std::size_t c_end,
               const Mill* mill, const MillLiners& liners, const std::vector<PlaneWall>& planes,
               WallHitList& hits, MeshContactScratch& mesh_scratch) {
  constexpr int slots = WallContacts::slots;
  const int liner_first = lifter_first + (mill ? mill->lifter_count() : 0);
  const int plane_first = liner_first + static_cast<int>(mill ? liners.meshes.size() : 0);
  // The liners' facet caches, if the last rebuild made them for these liners.
  const bool cached = walls.facet_cache.size() == walls.size() * liners.meshes.size();
  hits.count = 0;
  // Most candidates touch nothing: a cheap test first frees their slots and keeps the others.
  std::uint32_t near[wall_block];
  std::size_t near_count = 0;
  int ignored[slots];
  for (std::size_t c = c_begin; c < c_end; ++c) {
    const std::uint32_t i = walls.ball[c];
    const bool may_touch =
        !planes.empty() || (mill && mill->may_touch({v.x[i], v.y[i], v.z[i]}, v.radius[i])) ||
        (mill && liners.may_touch(v.x[i] * v.x[i] + v.y[i] * v.y[i], v.radius[i]));
    near[near_count] = static_cast<std::uint32_t>(c);
    near_count += may_touch ? 1 : 0;
    int* freed = may_touch ? ignored : &walls.part[c * slots];
    for (int s = 0; s < slots; ++s) freed[s] = -1;
  }
  for (std::size_t k = 0; k < near_count; ++k) {
    const std::size_t c = near[k];
    const std::uint32_t i = walls.ball[c];
    const Vec3 centre{v.x[i], v.y[i], v.z[i]};
    const double r = v.radius[i];
    int* part = &walls.part[c * slots];
    // The hits, part by part. A part touched again keeps its slot (and spring): mark it.
    const std::size_t first = hits.count;
    unsigned held = 0;  // bit s: slot s is held by a current hit
    const auto add = [&](const WallHit& hit) {
      int s = -1;
      for (int t = slots - 1; t >= 0; --t)
        if (part[t] == hit.part && !((held >> t) & 1u)) s = t;
      if (s >= 0) held |= 1u << s;
      hits.append(i, s, torque_class(hit.part, liner_first, plane_first), hit);
    };
    WallHit hit;
    if (mill) {
      if (mill->shell_contact(centre, r, hit)) add(hit);
      if (mill->end_contact(0, centre, r, hit)) add(hit);
      if (mill->end_contact(1, centre, r, hit)) add(hit);
      if (mill->lifter_count() > 0) {
        HitBuffer bars;
        const int n = mill->lifter_contacts(centre, r, bars.hit,
                                            max_wall_hits - static_cast<int>(hits.count - first));
        for (int h = 0; h < n; ++h) add(bars.hit[h]);
      }
      for (std::size_t l = 0; l < liners.meshes.size(); ++l) {
        const int room = max_wall_hits - static_cast<int>(hits.count - first);
        if (room == 0) break;
        HitBuffer found;
        const int n = liners.meshes[l].contacts(
            centre, r, mill->cos_angle(), mill->sin_angle(), mill->angular_velocity(),
            liner_first + static_cast<int>(l), found.hit, room, mesh_scratch,
            cached ? &walls.facet_cache[c * liners.meshes.size() + l] : nullptr);
        for (int h = 0; h < n; ++h) {
          add(found.hit[h]);
          hits.facet[hits.count - 1] = found.hit[h].facet;
        }
      }
    }
    for (std::size_t w = 0; w < planes.size() && hits.count - first < max_wall_hits; ++w)
      if (plane_contact(planes[w], plane_first + static_cast<int>(w), centre, r, hit)) add(hit);

    // A new contact takes a slot that no current hit holds (a free one first) and a zero
    // spring; the slots of parts no longer touched are freed.
    const Vec3* history = &walls.history[c * slots];
    for (std::size_t q = first; q < hits.count; ++q) {
      int s = static_cast<int>(hits.slot[q]);
      const bool fresh = s < 0;
      if (fresh) {
        s = 0;
        while (s < slots && (((held >> s) & 1u) || part[s] >= 0)) ++s;  // a free slot...
        if (s == slots)
          for (s = 0; (held >> s) & 1u;) ++s;  // ...or one whose part is no longer touched
        held |= 1u << s;
        part[s] = hits.part[q];
      }
      const Vec3 spring = fresh ? Vec3{} : history[s];
      hits.slot[q] = static_cast<std::int64_t>(c * slots + s);
      hits.fresh[q] = fresh ? 1 : 0;
      hits.hx[q] = spring.x;
      hits.hy[q] = spring.y;
      hits.hz[q] = spring.z;
    }
    for (int s = 0; s < slots; ++s)
      if (!((held >> s) & 1u)) part[s] = -1;
  }
}

// Pass 2: the contact law of hits [0, hits.count), a vector at a time (the list is padded to
// whole vectors with copies of the last hit).
template <bool Uniform, bool Rolling>
void contact_law(const LawLanes<V>& law, const View& v, WallHitList& hits) {
  const D d;
  const VectorLanes o{d};
  const std::size_t lanes = hn::Lanes(d);
  const V half = hn::Set(d, 0.5), one = hn::Set(d, 1.0);
  const V r0 = hn::Set(d, v.radius[0]), m0 = hn::Set(d, v.mass[0]), inverse_r0 = one / r0;
  hits.pad(lanes);
  for (std::size_t q = 0; q < hits.count; q += lanes) {
    const std::int64_t* HWY_RESTRICT i = hits.ball + q;
    const V r = Uniform ? r0 : gather(v.radius, i);
    const V m = Uniform ? m0 : gather(v.mass, i);
    const V nx = hn::LoadU(d, hits.nx + q), ny = hn::LoadU(d, hits.ny + q),
            nz = hn::LoadU(d, hits.nz + q);
    const V wx = gather(v.wx, i), wy = gather(v.wy, i), wz = gather(v.wz, i);
    // Relative velocity of the ball's contact point: v - r w x n - u_wall.
    const V rvx = gather(v.vx, i) - r * (wy * nz - wz * ny) - hn::LoadU(d, hits.ux + q);
    const V rvy = gather(v.vy, i) - r * (wz * nx - wx * nz) - hn::LoadU(d, hits.uy + q);
    const V rvz = gather(v.vz, i) - r * (wx * ny - wy * nx) - hn::LoadU(d, hits.uz + q);
    const V overlap = hn::LoadU(d, hits.overlap + q);
    V hx = hn::LoadU(d, hits.hx + q), hy = hn::LoadU(d, hits.hy + q),
      hz = hn::LoadU(d, hits.hz + q);
    V fx, fy, fz, ftx, fty, ftz, trx, try_, trz, elastic;
    // A wall has infinite radius and mass: R* = r, m* = m.
    hertz_mindlin_lanes<Rolling>(o, law, overlap, nx, ny, nz, rvx, rvy, rvz,
                                 wx - hn::LoadU(d, hits.sx + q), wy - hn::LoadU(d, hits.sy + q),
                                 wz - hn::LoadU(d, hits.sz + q), r, m, hx, hy, hz, fx, fy, fz, ftx,
                                 fty, ftz, trx, try_, trz, elastic);
    // Torque on the ball: r (-n) x F_t + T_r. Reaction on the wall: the force -F at the
    // contact point and the torque -T_r, about z: (p x -F)_z - T_r,z.
    const V lx = nz * fty - ny * ftz, ly = nx * ftz - nz * ftx, lz = ny * ftx - nx * fty;
    const V px = hn::LoadU(d, hits.px + q), py = hn::LoadU(d, hits.py + q);
    hn::StoreU(fx, d, hits.fx + q);
    hn::StoreU(fy, d, hits.fy + q);
    hn::StoreU(fz, d, hits.fz + q);
    hn::StoreU(r * lx + trx, d, hits.tx + q);
    hn::StoreU(r * ly + try_, d, hits.ty + q);
    hn::StoreU(r * lz + trz, d, hits.tz + q);
    hn::StoreU(py * fx - px * fy - trz, d, hits.wall_torque_z + q);
    hn::StoreU(hx, d, hits.hx + q);
    hn::StoreU(hy, d, hits.hy + q);
    hn::StoreU(hz, d, hits.hz + q);
    const V normal_speed = rvx * nx + rvy * ny + rvz * nz;
    hn::StoreU(half * m * normal_speed * normal_speed, d, hits.energy + q);
    // F_t is tangential, so F_t . v = F_t . v_t.
    hn::StoreU(hn::Abs(ftx * rvx + fty * rvy + ftz * rvz), d, hits.shear_power + q);
    hn::StoreU(overlap * (Uniform ? inverse_r0 : one / r), d, hits.relative_overlap + q);
  }
}

}  // namespace

void WallHitList::pad(std::size_t lanes) {
  if (count == 0) return;
  const std::size_t last = count - 1;
  for (std::size_t q = count; q % lanes != 0; ++q) {
    ball[q] = ball[last];
    overlap[q] = overlap[last];
    for (double* a : {nx, ny, nz, px, py, pz, ux, uy, uz, sx, sy, sz, hx, hy, hz}) a[q] = a[last];
  }
}

static_assert(max_lanes <= WallHitList::padding, "a vector of hits must fit the list's padding");

void WallStage::prepare(int threads) {
  hits_.resize(threads);
  mesh_scratch_.resize(threads);
  wear_records_.resize(threads);
  first_block_.clear();
}

void WallStage::assign_blocks(const WallContacts& walls,
                              const std::vector<std::size_t>& first_ball) {
  const std::size_t blocks = (walls.size() + wall_block - 1) / wall_block;
  const std::size_t teams = first_ball.size();
  first_block_.assign(teams + 1, blocks);
  std::size_t b = 0;
  for (std::size_t t = 0; t < teams; ++t) {
    while (b < blocks && walls.ball[b * wall_block] < first_ball[t]) ++b;
    first_block_[t] = t == 0 ? 0 : b;
  }
}

namespace {

// Where pass 3 records wear: a map (null: no wear this step), the step and the thread's list.
struct WearSink {
  const WearMap* map = nullptr;
  double dt = 0.0;
  std::vector<WearRecord>* records = nullptr;
};

// Passes 1-3 over the blocks of candidates this thread is given.
template <bool Uniform, bool Rolling>
void blocks_forces(const LawLanes<V>& law, const View& v, WallContacts& walls, const Mill* mill,
                   const MillLiners& liners, const std::vector<PlaneWall>& planes, bool record,
                   CollisionSpectrum& spectrum, const WearSink& wear, WallHitList& hits,
                   MeshContactScratch& mesh_scratch, std::size_t block,
                   std::array<double, wall_torque_classes>& torque, Vec3& force,
                   double& worst_overlap) {
  const std::size_t c_begin = block * wall_block,
                    c_end = std::min(walls.size(), (block + 1) * wall_block);
  find_hits(v, walls, c_begin, c_end, mill, liners, planes, hits, mesh_scratch);
  torque.fill(0.0);
  force = Vec3{};
  if (hits.count == 0) return;
  contact_law<Uniform, Rolling>(law, v, hits);

  // Pass 3: book-keeping in hit order. A ball's hits are consecutive: their forces are summed
  // and added to the ball once.
  double* HWY_RESTRICT fx = v.fx;
  double* HWY_RESTRICT fy = v.fy;
  double* HWY_RESTRICT fz = v.fz;
  double* HWY_RESTRICT tx = v.tx;
  double* HWY_RESTRICT ty = v.ty;
  double* HWY_RESTRICT tz = v.tz;
  Vec3* history = walls.history.data();
  std::int64_t current = hits.ball[0];
  double sfx = 0.0, sfy = 0.0, sfz = 0.0, stx = 0.0, sty = 0.0, stz = 0.0;
  for (std::size_t q = 0; q < hits.count; ++q) {
    const std::int64_t i = hits.ball[q];
    if (i != current) {
      fx[current] += sfx;
      fy[current] += sfy;
      fz[current] += sfz;
      tx[current] += stx;
      ty[current] += sty;
      tz[current] += stz;
      sfx = sfy = sfz = stx = sty = stz = 0.0;
      current = i;
    }
    const double f_x = hits.fx[q], f_y = hits.fy[q], f_z = hits.fz[q];
    sfx += f_x;
    sfy += f_y;
    sfz += f_z;
    stx += hits.tx[q];
    sty += hits.ty[q];
    stz += hits.tz[q];
    history[hits.slot[q]] = Vec3{hits.hx[q], hits.hy[q], hits.hz[q]};
    if (record && hits.fresh[q]) spectrum.record(CollisionSpectrum::particle_wall, hits.energy[q]);
    if (wear.map) {
      const Vec3 point = mill->to_mill_frame({hits.px[q], hits.py[q], hits.pz[q]});
      const int cell = wear.map->cell(hits.part[q], point, hits.facet[q]);
      if (cell >= 0)
        wear.records->push_back(
            {cell, hits.shear_power[q] * wear.dt, hits.fresh[q] ? hits.energy[q] : 0.0});
    }
    torque[hits.torque[q]] += hits.wall_torque_z[q];
    force.x -= f_x;
    force.y -= f_y;
    force.z -= f_z;
    worst_overlap = std::max(worst_overlap, hits.relative_overlap[q]);
  }
  fx[current] += sfx;
  fy[current] += sfy;
  fz[current] += sfz;
  tx[current] += stx;
  ty[current] += sty;
  tz[current] += stz;
}

}  // namespace

WallOutcome WallStage::run(const ContactLaw& law, double dt, bool uniform, Particles& p,
                           WallContacts& walls, const Mill* mill, const MillLiners& liners,
                           const std::vector<PlaneWall>& planes, bool record,
                           std::vector<CollisionSpectrum>& spectra, WearMap* wear) {
  const View v{p.position.x.data(),
               p.position.y.data(),
               p.position.z.data(),
               p.velocity.x.data(),
               p.velocity.y.data(),
               p.velocity.z.data(),
               p.angular_velocity.x.data(),
               p.angular_velocity.y.data(),
               p.angular_velocity.z.data(),
               p.radius.data(),
               p.mass.data(),
               p.force.x.data(),
               p.force.y.data(),
               p.force.z.data(),
               p.torque.x.data(),
               p.torque.y.data(),
               p.torque.z.data()};
  const std::size_t blocks = (walls.size() + wall_block - 1) / wall_block;
  if (sums_.size() != blocks) sums_.resize(blocks);  // allocates only when the list grows
  const LawLanes<V> lanes = law_lanes<V>(VectorLanes{D()}, law, dt);
  // The contact law's variant, chosen once: one material (fixed R*, m*), rolling resistance.
  const bool rolling = law.rolling_friction > 0.0;
  auto* const forces = uniform
                           ? (rolling ? &blocks_forces<true, true> : &blocks_forces<true, false>)
                           : (rolling ? &blocks_forces<false, true> : &blocks_forces<false, false>);
  double worst_overlap = 0.0;
#pragma omp parallel num_threads(threads()) reduction(max : worst_overlap)
  {
    const int t = omp_get_thread_num();
    const WearSink sink{record && mill ? wear : nullptr, dt, &wear_records_[t]};
    wear_records_[t].clear();
    // Thread t takes the t-th run of consecutive blocks, so the records added in thread order
    // below are in block order whatever the split.
    const std::size_t team = static_cast<std::size_t>(omp_get_num_threads());
    const bool assigned = first_block_.size() == team + 1 && first_block_[team] == blocks;
    const std::size_t u = static_cast<std::size_t>(t);
    const std::size_t first = assigned ? first_block_[u] : blocks * u / team,
                      last = assigned ? first_block_[u + 1] : blocks * (u + 1) / team;
    for (std::size_t block = first; block < last; ++block)
      forces(lanes, v, walls, mill, liners, planes, record, spectra[t], sink, hits_[t],
             mesh_scratch_[t], block, sums_[block].torque, sums_[block].force, worst_overlap);
  }
  if (record && mill && wear)
    for (const std::vector<WearRecord>& records : wear_records_)
      for (const WearRecord& r : records) wear->add(r);
  WallOutcome out;
  for (const BlockSums& s : sums_) {
    for (int k = 0; k < wall_torque_classes; ++k) out.torque[k] += s.torque[k];
    out.force += s.force;
  }
  out.worst_overlap = worst_overlap;
  return out;
}

}  // namespace millsim
