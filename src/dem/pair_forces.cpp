#include "dem/pair_forces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <type_traits>

#include "dem/simd_lanes.hpp"
#if defined(__BMI2__)
#include <immintrin.h>
#endif

namespace millsim {

namespace hn = simd::hn;

namespace {

using simd::D;
using simd::DI;
using simd::gather;
using simd::M;
using simd::max_lanes;
using simd::V;
using simd::VectorLanes;

// Stores the lanes of v where `mask` is true, packed, at p (and whatever after them, up to a
// vector's length). AVX-512 compresses in a register and stores the whole vector (its
// compressing store to memory is microcoded and slow on AMD's cores); AVX2 permutes by a
// table; other targets pack lane by lane (Highway's emulated compress is slower still).
#if HWY_TARGET == HWY_AVX2
// For each 4-bit mask, the 32-bit lanes that move the chosen 64-bit lanes to the front.
struct CompressTable {
  alignas(32) std::int32_t lanes[16][8];
  constexpr CompressTable() : lanes{} {
    for (int bits = 0; bits < 16; ++bits) {
      int at = 0;
      for (int c = 0; c < 4; ++c)
        if ((bits >> c) & 1) {
          lanes[bits][2 * at] = 2 * c;
          lanes[bits][2 * at + 1] = 2 * c + 1;
          ++at;
        }
    }
  }
};
constexpr CompressTable compress_table;
#endif

template <class DV, class VV, class MM, typename T>
inline void pack(DV d, VV v, MM mask, std::uint64_t bits, T* HWY_RESTRICT p) {
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  (void)bits;
  (void)d;
  if constexpr (std::is_floating_point_v<T>)
    _mm512_storeu_pd(p, _mm512_maskz_compress_pd(mask.raw, v.raw));
  else
    _mm512_storeu_si512(p, _mm512_maskz_compress_epi64(mask.raw, v.raw));
#elif HWY_TARGET == HWY_AVX2
  // A permutation from a table: the compressed vector in a register, stored whole.
  (void)d;
  (void)mask;
  static_assert(!std::is_floating_point_v<T>, "AVX2 packs 64-bit integers");
  const __m256i order =
      _mm256_load_si256(reinterpret_cast<const __m256i*>(compress_table.lanes[bits & 15u]));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), _mm256_permutevar8x32_epi32(v.raw, order));
#else
  (void)mask;
  alignas(64) T lanes[max_lanes];
  hn::Store(v, d, lanes);
  std::size_t at = 0;
  for (std::size_t c = 0; c < hn::Lanes(d); ++c) {
    p[at] = lanes[c];
    at += (bits >> c) & 1u;
  }
#endif
}

// |d|^2 with explicit fused operations: loop 1 and loop 2 compute it from the same
// differences and must get the same bits (a pair loop 1 finds touching must not come out
// separated in the contact law), whatever the compiler would contract on its own.
inline V squared_length(V dx, V dy, V dz) {
  return hn::MulAdd(dz, dz, hn::MulAdd(dy, dy, dx * dx));
}

std::uint64_t mask_bits(M m) {
  std::uint8_t bits[8] = {};
  hn::StoreMaskBits(D(), m, bits);
  std::uint64_t b;
  std::memcpy(&b, bits, sizeof b);
  return b;
}

// The lanes whose byte flag (one byte per entry, 0 or 1) is set; `valid` bytes are read.
M flags_mask(const std::uint8_t* HWY_RESTRICT flags, std::size_t valid) {
  std::uint64_t word = 0;
  if (valid == hn::Lanes(D()))
    std::memcpy(&word, flags, hn::Lanes(D()));
  else
    for (std::size_t c = 0; c < valid; ++c) word |= std::uint64_t{flags[c]} << (8 * c);
#if defined(__BMI2__)
  const std::uint64_t packed = _pext_u64(word, 0x0101010101010101ull);
#else
  std::uint64_t packed = 0;
  for (std::size_t c = 0; c < 8; ++c) packed |= ((word >> (8 * c)) & 1u) << c;
#endif
  const std::uint8_t bits[8] = {static_cast<std::uint8_t>(packed)};
  return hn::LoadMaskBits(D(), bits);
}

// The arrays the stage reads and writes.
struct View {
  const double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *radius, *mass;
  double *fx, *fy, *fz, *tx, *ty, *tz;
  const std::uint32_t* row;
  const std::int32_t* partner;
  float *hx, *hy, *hz;  // the springs, single precision (neighbour_list.hpp)
  std::uint8_t* touching;
};

constexpr std::size_t chunk = 256;  // entries per pass: the scratch below stays in L1/L2

// The touching entries of a chunk, packed (loop 1 writes their entries, loop 2 and 3 read
// them).
struct Scratch {
  alignas(64) std::int64_t entry[chunk + max_lanes], i[chunk + max_lanes], j[chunk + max_lanes];
  alignas(64) double fx[chunk + max_lanes], fy[chunk + max_lanes], fz[chunk + max_lanes];
  alignas(64) double tix[chunk + max_lanes], tiy[chunk + max_lanes], tiz[chunk + max_lanes];
  alignas(64) double tjx[chunk + max_lanes], tjy[chunk + max_lanes], tjz[chunk + max_lanes];
  alignas(64) double hx[chunk + max_lanes], hy[chunk + max_lanes], hz[chunk + max_lanes];
  alignas(64) double energy[chunk + max_lanes], relative[chunk + max_lanes];
};

// Loop 1: which entries of [k0, k0 + count) touch; pairs that have separated forget their
// springs, the touching ones' entries are packed into s (only the entry: a third of the
// entries touch, so loop 2 gathers their positions again rather than loop 1 packing eight
// arrays). Returns how many.
template <bool Uniform, bool Full>
HWY_INLINE void test_vector(const View& v, std::size_t k, std::size_t valid, V reach0, Scratch& s,
                            std::size_t& m) {
  const D d;
  const DI di;
  const std::uint32_t* ii = v.row + k;
  const std::int32_t* jj = v.partner + k;
  alignas(64) std::int32_t tail_i[max_lanes], tail_j[max_lanes];
  if constexpr (!Full) {  // a short last vector repeats its last entry
    for (std::size_t l = 0; l < hn::Lanes(d); ++l) {
      tail_i[l] = static_cast<std::int32_t>(v.row[k + std::min(l, valid - 1)]);
      tail_j[l] = v.partner[k + std::min(l, valid - 1)];
    }
    ii = reinterpret_cast<const std::uint32_t*>(tail_i);
    jj = tail_j;
  }
  const V dx = gather(v.x, ii) - gather(v.x, jj), dy = gather(v.y, ii) - gather(v.y, jj),
          dz = gather(v.z, ii) - gather(v.z, jj);
  const V reach = Uniform ? reach0 : gather(v.radius, ii) + gather(v.radius, jj);
  const V distance2 = squared_length(dx, dy, dz);
  M touch = distance2 < reach * reach;
  if constexpr (!Full) touch = hn::And(hn::FirstN(d, valid), touch);
  const M was = flags_mask(v.touching + k, Full ? hn::Lanes(d) : valid);
  const std::uint64_t separated = mask_bits(hn::AndNot(touch, was));
  if (separated != 0)
    for (std::size_t l = 0; l < valid; ++l)
      if ((separated >> l) & 1u) {  // the pair has separated: forget its spring
        v.touching[k + l] = 0;
        v.hx[k + l] = v.hy[k + l] = v.hz[k + l] = 0.0f;
      }
  // No early return when no lane touches: a third of the entries touch, so a vector with none
  // comes at random (one in five), and the mispredicted branch cost more than the store.
  pack(di, hn::Iota(di, static_cast<std::int64_t>(k)), hn::RebindMask(di, touch), mask_bits(touch),
       s.entry + m);
  m += hn::CountTrue(d, touch);
}

template <bool Uniform>
std::size_t find_contacts(const View& v, std::size_t k0, std::size_t count, Scratch& s) {
  const std::size_t lanes = hn::Lanes(D());
  const V reach0 = hn::Set(D(), 2.0 * v.radius[0]);
  std::size_t m = 0, c = 0;
  for (; c + lanes <= count; c += lanes) test_vector<Uniform, true>(v, k0 + c, lanes, reach0, s, m);
  if (c < count) test_vector<Uniform, false>(v, k0 + c, count - c, reach0, s, m);
  for (std::size_t q = 0; q < m; ++q) {
    s.i[q] = v.row[s.entry[q]];
    s.j[q] = v.partner[s.entry[q]];
  }
  return m;
}

// Loop 2: the contact law of packed contacts [0, m), a vector at a time (the scratch is
// padded past m with copies of the last contact, whose results are not used).
template <bool Uniform, bool Rolling>
void contact_law(const LawLanes<V>& law, const View& v, std::size_t m, Scratch& s) {
  const D d;
  const VectorLanes o{d};
  const std::size_t lanes = hn::Lanes(d);
  const V half = hn::Set(d, 0.5);
  for (std::size_t q = m; q % lanes != 0; ++q) {  // pad the last vector
    s.entry[q] = s.entry[m - 1];
    s.i[q] = s.i[m - 1];
    s.j[q] = s.j[m - 1];
  }
  for (std::size_t q = 0; q < m; q += lanes) {
    const std::int64_t* HWY_RESTRICT i = s.i + q;
    const std::int64_t* HWY_RESTRICT j = s.j + q;
    const std::int64_t* HWY_RESTRICT e = s.entry + q;
    const V ri = Uniform ? hn::Set(d, v.radius[0]) : gather(v.radius, i);
    const V rj = Uniform ? ri : gather(v.radius, j);
    const V mi = Uniform ? hn::Set(d, v.mass[0]) : gather(v.mass, i);
    const V mj = Uniform ? mi : gather(v.mass, j);
    // The same differences as loop 1's, so the same bits.
    const V dx = gather(v.x, i) - gather(v.x, j), dy = gather(v.y, i) - gather(v.y, j),
            dz = gather(v.z, i) - gather(v.z, j);
    const V distance2 = squared_length(dx, dy, dz);
    const V distance = hn::Sqrt(distance2);
    const V inverse_distance = hn::Set(d, 1.0) / distance;
    const V nx = dx * inverse_distance, ny = dy * inverse_distance, nz = dz * inverse_distance;
    const V wxi = gather(v.wx, i), wyi = gather(v.wy, i), wzi = gather(v.wz, i);
    const V wxj = gather(v.wx, j), wyj = gather(v.wy, j), wzj = gather(v.wz, j);
    // Relative velocity of the contact point: v_i - v_j - (r_i w_i + r_j w_j) x n.
    const V ax = ri * wxi + rj * wxj, ay = ri * wyi + rj * wyj, az = ri * wzi + rj * wzj;
    const V rvx = gather(v.vx, i) - gather(v.vx, j) - (ay * nz - az * ny);
    const V rvy = gather(v.vy, i) - gather(v.vy, j) - (az * nx - ax * nz);
    const V rvz = gather(v.vz, i) - gather(v.vz, j) - (ax * ny - ay * nx);
    const V reach = ri + rj;
    const V overlap = reach - distance;
    const V effective_radius = Uniform ? half * ri : ri * rj / reach;
    const V effective_mass = Uniform ? half * mi : mi * mj / (mi + mj);
    V hx = gather(v.hx, e), hy = gather(v.hy, e), hz = gather(v.hz, e);
    V fx, fy, fz, ftx, fty, ftz, trx, try_, trz, elastic;
    hertz_mindlin_lanes<Rolling>(o, law, overlap, nx, ny, nz, rvx, rvy, rvz, wxi - wxj, wyi - wyj,
                                 wzi - wzj, effective_radius, effective_mass, hx, hy, hz, fx, fy,
                                 fz, ftx, fty, ftz, trx, try_, trz, elastic);
    // Lever of the tangential force about each centre: (-n) x F_t, times the radius.
    const V lx = nz * fty - ny * ftz, ly = nx * ftz - nz * ftx, lz = ny * ftx - nx * fty;
    hn::StoreU(fx, d, s.fx + q);
    hn::StoreU(fy, d, s.fy + q);
    hn::StoreU(fz, d, s.fz + q);
    hn::StoreU(ri * lx + trx, d, s.tix + q);
    hn::StoreU(ri * ly + try_, d, s.tiy + q);
    hn::StoreU(ri * lz + trz, d, s.tiz + q);
    hn::StoreU(rj * lx - trx, d, s.tjx + q);
    hn::StoreU(rj * ly - try_, d, s.tjy + q);
    hn::StoreU(rj * lz - trz, d, s.tjz + q);
    hn::StoreU(hx, d, s.hx + q);
    hn::StoreU(hy, d, s.hy + q);
    hn::StoreU(hz, d, s.hz + q);
    // Impact energy 0.5 m* v_n^2 (loop 3 records it for the contacts that begin now).
    const V normal_speed = rvx * nx + rvy * ny + rvz * nz;
    hn::StoreU(half * effective_mass * normal_speed * normal_speed, d, s.energy + q);
    hn::StoreU(overlap / hn::Min(ri, rj), d, s.relative + q);
  }
}

}  // namespace

void PairStage::partition(const NeighbourList& nl, int threads) {
  const std::size_t n = nl.offset.empty() ? 0 : nl.offset.size() - 1;
  // A row's cost in distance tests (quick slice, perf: 2.6 ns a test): its entries, and the
  // ball's own passes (the kick and drift, its wall candidates: 4.7 ns), about 2. (Weighting the
  // touching entries by the contact law's cost, about 8 tests, moved the split by 0.3 % of the
  // rows; and the flags at a restart are not those of the last build, so a resumed run would
  // split differently and lose its bits.)
  // The cost of the rows before row i is ball_cost i + offset[i].
  constexpr double ball_cost = 2.0;
  const double total = ball_cost * static_cast<double>(n) + (n ? nl.offset[n] : 0.0);
  block_.assign(threads + 1, static_cast<std::uint32_t>(n));
  block_[0] = 0;
  std::size_t i = 0;
  for (int t = 1; t < threads; ++t) {
    const double target = total * t / threads;
    while (i < n && ball_cost * static_cast<double>(i) + nl.offset[i] < target) ++i;
    block_[t] = static_cast<std::uint32_t>(i);
  }
  deferred_.resize(threads);
}

namespace {

template <bool Uniform, bool Rolling>
void block_forces(const LawLanes<V>& law, const View& v, std::size_t k_begin, std::size_t k_end,
                  std::uint32_t own_end, bool record, CollisionSpectrum& spectrum,
                  std::vector<PairStage::Deferred>& deferred, PairOutcome& mine) {
  // A few tens of kB per thread: on the heap, not the thread's stack, made once per thread.
  static thread_local std::unique_ptr<Scratch> scratch;
  if (!scratch) scratch = std::make_unique<Scratch>();
  Scratch& s = *scratch;
  for (std::size_t k0 = k_begin; k0 < k_end; k0 += chunk) {
    const std::size_t m = find_contacts<Uniform>(v, k0, std::min(chunk, k_end - k0), s);
    if (m == 0) continue;
    contact_law<Uniform, Rolling>(law, v, m, s);
    // Loop 3: both balls receive their share, in entry order; ball i's is summed in
    // registers along its row and added when the row ends.
    double* HWY_RESTRICT fx = v.fx;
    double* HWY_RESTRICT fy = v.fy;
    double* HWY_RESTRICT fz = v.fz;
    double* HWY_RESTRICT tx = v.tx;
    double* HWY_RESTRICT ty = v.ty;
    double* HWY_RESTRICT tz = v.tz;
    std::int64_t current = s.i[0];
    double sfx = 0.0, sfy = 0.0, sfz = 0.0, stx = 0.0, sty = 0.0, stz = 0.0;
    for (std::size_t q = 0; q < m; ++q) {
      const std::int64_t i = s.i[q], j = s.j[q], e = s.entry[q];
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
      v.hx[e] = static_cast<float>(s.hx[q]);
      v.hy[e] = static_cast<float>(s.hy[q]);
      v.hz[e] = static_cast<float>(s.hz[q]);
      if (v.touching[e] == 0) {  // a contact that begins now
        v.touching[e] = 1;
        if (record) spectrum.record(CollisionSpectrum::particle_particle, s.energy[q]);
      }
      const double f_x = s.fx[q], f_y = s.fy[q], f_z = s.fz[q];
      sfx += f_x;
      sfy += f_y;
      sfz += f_z;
      stx += s.tix[q];
      sty += s.tiy[q];
      stz += s.tiz[q];
      if (static_cast<std::uint32_t>(j) < own_end) {
        fx[j] -= f_x;
        fy[j] -= f_y;
        fz[j] -= f_z;
        tx[j] += s.tjx[q];
        ty[j] += s.tjy[q];
        tz[j] += s.tjz[q];
      } else {
        deferred.push_back(
            {static_cast<std::uint32_t>(j), -f_x, -f_y, -f_z, s.tjx[q], s.tjy[q], s.tjz[q]});
      }
      if (s.relative[q] > mine.worst_overlap) {
        mine.worst_overlap = s.relative[q];
        mine.worst_entry = static_cast<std::size_t>(e);
      }
    }
    fx[current] += sfx;
    fy[current] += sfy;
    fz[current] += sfz;
    tx[current] += stx;
    ty[current] += sty;
    tz[current] += stz;
  }
}

}  // namespace

PairOutcome PairStage::run(const ContactLaw& law, double dt, bool uniform, Particles& p,
                           NeighbourList& nl, bool record,
                           std::vector<CollisionSpectrum>& spectra) {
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
               p.torque.z.data(),
               nl.row.data(),
               nl.partner.data(),
               nl.history.x.data(),
               nl.history.y.data(),
               nl.history.z.data(),
               nl.touching.data()};
  const int threads = this->threads();
  std::vector<PairOutcome>& outcome = outcome_;
  outcome.assign(threads, PairOutcome{});
  const LawLanes<V> lanes = law_lanes<V>(VectorLanes{D()}, law, dt);
  // The contact law's variant, chosen once: one material (fixed R*, m*), rolling resistance.
  const bool rolling = law.rolling_friction > 0.0;
  auto* const forces = uniform
                           ? (rolling ? &block_forces<true, true> : &block_forces<true, false>)
                           : (rolling ? &block_forces<false, true> : &block_forces<false, false>);

#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const std::uint32_t own_begin = block_[t], own_end = block_[t + 1];
    std::vector<Deferred>& deferred = deferred_[t];
    deferred.clear();
    PairOutcome mine;
    forces(lanes, v, nl.offset[own_begin], nl.offset[own_end], own_end, record, spectra[t],
           deferred, mine);
    outcome[t] = mine;
    // The deferred shares, added by the owner of each partner, threads in order.
#pragma omp barrier
    for (int u = 0; u < t; ++u)
      for (const Deferred& d : deferred_[u]) {
        if (d.j < own_begin || d.j >= own_end) continue;
        v.fx[d.j] += d.fx;
        v.fy[d.j] += d.fy;
        v.fz[d.j] += d.fz;
        v.tx[d.j] += d.tx;
        v.ty[d.j] += d.ty;
        v.tz[d.j] += d.tz;
      }
  }
  PairOutcome worst;
  for (const PairOutcome& o : outcome)
    if (o.worst_overlap > worst.worst_overlap) worst = o;
  return worst;
}

}  // namespace millsim
