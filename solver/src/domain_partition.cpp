// The domain layer's partition: recursive coordinate bisection (balance), the migration of the
// particles that change rank, and the Morton order of each rank's particles. The halo and the
// reductions are in domain.cpp.
#include "deflect/solver/domain.hpp"

#include "deflect/solver/parallel.hpp"
#include "domain_copy.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

namespace deflect::solver {

using detail::copy_field;

namespace {

std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

void Domain::migrate(ParticleStore& store, const std::vector<int>& destination) {
  const auto copiers = field_copiers(role::migrate);
  std::size_t record = 0;
  for (const auto& c : copiers) record += c.bytes;
  const std::size_t n = store.n_owned();

  // Only the leavers travel: a re-partition after the first moves a thin layer of particles, and
  // copying every particle's record out and back (as once done) cost more than the move itself.
  // The order the stayers and arrivals land in does not matter: balance() orders them along the
  // Morton curve by (key, id) next.
  std::vector<int> send_count(size_, 0), recv_count(size_, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (destination[i] != rank_) ++send_count[destination[i]];
  }
  MPI_Alltoall(send_count.data(), 1, MPI_INT, recv_count.data(), 1, MPI_INT, comm_);

  std::vector<int> send_bytes(size_), send_offset(size_), recv_bytes(size_), recv_offset(size_);
  std::size_t total_send = 0, total_recv = 0;
  for (int r = 0; r < size_; ++r) {
    send_offset[r] = static_cast<int>(total_send);
    send_bytes[r] = static_cast<int>(send_count[r] * record);
    total_send += send_bytes[r];
    recv_offset[r] = static_cast<int>(total_recv);
    recv_bytes[r] = static_cast<int>(recv_count[r] * record);
    total_recv += recv_bytes[r];
  }
  // The halo's buffers, grown and never shrunk. Each leaver's record has a fixed place (its
  // destination's offset plus its rank among the particles going there), so packing and unpacking
  // run on the threads.
  if (halo_send_.size() < total_send) halo_send_.resize(total_send);
  if (halo_recv_.size() < total_recv) halo_recv_.resize(total_recv);
  std::vector<std::size_t>& place = migrate_place_;
  place.resize(n);
  std::size_t first_leaver = n;
  {
    std::vector<std::size_t> cursor(send_offset.begin(), send_offset.end());
    for (std::size_t i = 0; i < n; ++i) {
      if (destination[i] == rank_) continue;
      first_leaver = std::min(first_leaver, i);
      place[i] = cursor[destination[i]];
      cursor[destination[i]] += record;
    }
  }
  char* send_buffer = halo_send_.data();
  parallel_for(n, [&](std::size_t i) {
    if (destination[i] == rank_) return;
    char* out = send_buffer + place[i];
    for (const auto& c : copiers) {
      copy_field(out, static_cast<const char*>(c.column(store)) + i * c.bytes, c.bytes);
      out += c.bytes;
    }
  });
  MPI_Alltoallv(halo_send_.data(), send_bytes.data(), send_offset.data(), MPI_BYTE, halo_recv_.data(),
                recv_bytes.data(), recv_offset.data(), MPI_BYTE, comm_);
  // The stayers close ranks in place, in their order (a stayer moves only towards the front).
  std::size_t stay = first_leaver;
  if (first_leaver < n) {
    std::vector<std::size_t>& kept = migrate_kept_;
    kept.clear();
    for (std::size_t i = first_leaver; i < n; ++i) {
      if (destination[i] == rank_) kept.push_back(i);
    }
    for (const auto& c : copiers) {
      char* column = static_cast<char*>(c.column(store));
      for (std::size_t k = 0; k < kept.size(); ++k)
        copy_field(column + (first_leaver + k) * c.bytes, column + kept[k] * c.bytes, c.bytes);
    }
    stay += kept.size();
  }
  const std::size_t arrivals = total_recv / (record == 0 ? 1 : record);
  store.resize_owned(stay + arrivals);
  const char* recv_buffer = halo_recv_.data();
  parallel_for(arrivals, [&](std::size_t i) {
    const char* in = recv_buffer + i * record;
    for (const auto& c : copiers) {
      copy_field(static_cast<char*>(c.column(store)) + (stay + i) * c.bytes, in, c.bytes);
      in += c.bytes;
    }
  });
}

void Domain::balance(ParticleStore& store, bool weight_by_time_bin) {
  store.resize_ghosts(0);
  if (size_ > 1) {
    const std::size_t n = store.n_owned();
    const auto& x = store.get<field::Position>();
    // A particle's work: 1, or with time bins its updates per base step, 2^bin (integers: the
    // sums are exact, so every rank and every order agree).
    const auto& bin = store.get<field::TimeBin>();
    auto work = [&](std::size_t i) -> long long { return weight_by_time_bin ? 1LL << bin[i] : 1LL; };
    // Every particle starts in the group of all ranks [0, size); each level halves every group
    // with more than one rank, cutting its particles at the coordinate that splits their work
    // in proportion to the ranks on either side. All groups of a level share one reduction.
    // Kept between calls: fresh vectors of every particle would be page-faulted in at each re-partition.
    std::vector<int>& group_lo = balance_group_lo_;
    std::vector<int>& group_hi = balance_group_hi_;
    group_lo.assign(n, 0);
    group_hi.assign(n, size_);
    for (;;) {
      // Groups are identified by their first rank; gather the ones that still need a cut.
      std::vector<int> lo_of_group, hi_of_group;
      {
        std::vector<int> hi_by_lo(size_, 0);
        for (std::size_t i = 0; i < n; ++i) hi_by_lo[group_lo[i]] = std::max(hi_by_lo[group_lo[i]], group_hi[i]);
        std::vector<int> global_hi(size_);
        MPI_Allreduce(hi_by_lo.data(), global_hi.data(), size_, MPI_INT, MPI_MAX, comm_);
        for (int r = 0; r < size_; ++r) {
          if (global_hi[r] - r > 1) {
            lo_of_group.push_back(r);
            hi_of_group.push_back(global_hi[r]);
          }
        }
      }
      if (lo_of_group.empty()) break;
      const std::size_t groups = lo_of_group.size();
      std::vector<int> group_index(size_, -1);
      for (std::size_t g = 0; g < groups; ++g) group_index[lo_of_group[g]] = static_cast<int>(g);

      // Bounding boxes and counts per group.
      std::vector<double> box_min(3 * groups, std::numeric_limits<double>::infinity());
      std::vector<double> box_max(3 * groups, -std::numeric_limits<double>::infinity());
      std::vector<long long> count(groups, 0);
      for (std::size_t i = 0; i < n; ++i) {
        const int g = group_index[group_lo[i]];
        if (g < 0) continue;
        count[g] += work(i);
        for (int a = 0; a < 3; ++a) {
          box_min[3 * g + a] = std::min(box_min[3 * g + a], x[i][a]);
          box_max[3 * g + a] = std::max(box_max[3 * g + a], x[i][a]);
        }
      }
      MPI_Allreduce(MPI_IN_PLACE, box_min.data(), static_cast<int>(3 * groups), MPI_DOUBLE, MPI_MIN, comm_);
      MPI_Allreduce(MPI_IN_PLACE, box_max.data(), static_cast<int>(3 * groups), MPI_DOUBLE, MPI_MAX, comm_);
      MPI_Allreduce(MPI_IN_PLACE, count.data(), static_cast<int>(groups), MPI_LONG_LONG, MPI_SUM, comm_);

      std::vector<int> axis(groups, 0);
      std::vector<double> cut_lo(groups), cut_hi(groups), target(groups);
      for (std::size_t g = 0; g < groups; ++g) {
        double widest = -1.0;
        for (int a = 0; a < 3; ++a) {
          const double w = box_max[3 * g + a] - box_min[3 * g + a];
          if (w > widest) {
            widest = w;
            axis[g] = a;
          }
        }
        cut_lo[g] = box_min[3 * g + axis[g]];
        cut_hi[g] = box_max[3 * g + axis[g]];
        const int ranks = hi_of_group[g] - lo_of_group[g];
        target[g] = static_cast<double>(count[g]) * static_cast<double>(ranks / 2) / ranks;
      }
      // Bisection on the cut coordinate: 60 halvings reach double precision of any box.
      std::vector<long long> below(groups);
      for (int iteration = 0; iteration < 60; ++iteration) {
        std::fill(below.begin(), below.end(), 0);
        for (std::size_t i = 0; i < n; ++i) {
          const int g = group_index[group_lo[i]];
          if (g < 0) continue;
          if (x[i][axis[g]] < 0.5 * (cut_lo[g] + cut_hi[g])) below[g] += work(i);
        }
        MPI_Allreduce(MPI_IN_PLACE, below.data(), static_cast<int>(groups), MPI_LONG_LONG, MPI_SUM, comm_);
        for (std::size_t g = 0; g < groups; ++g) {
          const double mid = 0.5 * (cut_lo[g] + cut_hi[g]);
          if (static_cast<double>(below[g]) < target[g]) cut_lo[g] = mid;
          else cut_hi[g] = mid;
        }
      }
      for (std::size_t i = 0; i < n; ++i) {
        const int g = group_index[group_lo[i]];
        if (g < 0) continue;
        const int middle = lo_of_group[g] + (hi_of_group[g] - lo_of_group[g]) / 2;
        if (x[i][axis[g]] < cut_hi[g]) group_hi[i] = middle;
        else group_lo[i] = middle;
      }
    }
    migrate(store, group_lo);
  }
  sort_along_morton_curve(store);
}

void Domain::sort_along_morton_curve(ParticleStore& store) {
  const std::size_t n = store.n_owned();
  const auto& x = store.get<field::Position>();
  const auto& id = store.get<field::GlobalId>();
  using Box = std::pair<Vec3, Vec3>;  // lower, upper corner
  const Vec3 inf = Vec3::Constant(std::numeric_limits<double>::infinity());
  const auto [lo, hi] = parallel_reduce(
      n, Box{inf, -inf},
      [&](std::size_t i, Box& b) {
        b.first = b.first.cwiseMin(x[i]);
        b.second = b.second.cwiseMax(x[i]);
      },
      [](Box& total, const Box& b) {
        total.first = total.first.cwiseMin(b.first);
        total.second = total.second.cwiseMax(b.second);
      });
  const Vec3 extent = (hi - lo).cwiseMax(Vec3::Constant(1e-300));
  std::vector<std::uint64_t>& key = morton_key_;
  key.resize(n);
  parallel_for(n, [&](std::size_t i) {
    const Vec3 s = ((x[i] - lo).cwiseQuotient(extent) * 2097151.0).cwiseMax(Vec3::Zero());
    key[i] = spread_bits(static_cast<std::uint64_t>(s[0])) | spread_bits(static_cast<std::uint64_t>(s[1])) << 1 |
             spread_bits(static_cast<std::uint64_t>(s[2])) << 2;
  });
  // (key, id) is a strict total order (ids are unique), so the sorted order is unique: each
  // thread sorts its block, and the blocks are merged pairwise.
  auto before = [&](std::size_t a, std::size_t b) { return key[a] != key[b] ? key[a] < key[b] : id[a] < id[b]; };
  std::vector<std::size_t>& order = morton_order_;
  order.resize(n);
  std::iota(order.begin(), order.end(), 0);
  const int threads = threads_for(n, 8192);
  parallel_region(threads, [&](int t) {
    const Block b = block_of(n, t, threads);
    std::sort(order.begin() + static_cast<std::ptrdiff_t>(b.begin), order.begin() + static_cast<std::ptrdiff_t>(b.end), before);
  });
  for (int t = 1; t < threads; ++t) {
    const auto middle = order.begin() + static_cast<std::ptrdiff_t>(block_of(n, t, threads).begin);
    const auto end = order.begin() + static_cast<std::ptrdiff_t>(block_of(n, t, threads).end);
    std::inplace_merge(order.begin(), middle, end, before);
  }
  store.permute_owned(order);
}

}  // namespace deflect::solver
