#include "deflect/solver/domain.hpp"

#include "deflect/solver/parallel.hpp"
#include "domain_copy.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <span>
#include <stdexcept>
#include <utility>

namespace deflect::solver {

using detail::copy_field;

namespace {

/// Squared distance from a point to an axis-aligned box (0 inside).
double squared_distance_to_box(const Vec3& x, const Vec3& lo, const Vec3& hi) {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    // max(lo - x, 0, x - hi) as selects, which compile without branches.
    const double below = lo[a] - x[a], above = x[a] - hi[a];
    const double outside = below > above ? below : above;
    const double d = outside > 0.0 ? outside : 0.0;
    d2 += d * d;
  }
  return d2;
}

}  // namespace

Domain::Domain(MPI_Comm comm, BoundaryBox box) : comm_(comm), box_(box) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  for (int a = 0; a < 3; ++a) {
    if (box_.periodic[a] && !(box_.upper[a] > box_.lower[a])) {
      throw std::invalid_argument("periodic axis needs upper > lower");
    }
  }
}

void global_sum(MPI_Comm comm, std::span<double> values) {
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM, comm);
}
void global_max(MPI_Comm comm, std::span<double> values) {
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_MAX, comm);
}

double Domain::min(double local) const {
  double global = 0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MIN, comm_);
  return global;
}
double Domain::max(double local) const {
  double global = 0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return global;
}
double Domain::sum(double local) const {
  double global = 0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_SUM, comm_);
  return global;
}
std::int64_t Domain::sum(std::int64_t local) const {
  long long in = local, out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  return out;
}
Vec3 Domain::sum(const Vec3& local) const {
  Vec3 global;
  MPI_Allreduce(local.data(), global.data(), 3, MPI_DOUBLE, MPI_SUM, comm_);
  return global;
}
std::vector<double> Domain::sum(const std::vector<double>& local) const {
  std::vector<double> global(local.size());
  MPI_Allreduce(local.data(), global.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, comm_);
  return global;
}

void Domain::wrap_periodic(ParticleStore& store) const {
  if (!box_.periodic[0] && !box_.periodic[1] && !box_.periodic[2]) return;
  auto& x = store.get<field::Position>();
  parallel_for(store.n_owned(), [&](std::size_t i) {
    for (int a = 0; a < 3; ++a) {
      if (!box_.periodic[a]) continue;
      const double length = box_.upper[a] - box_.lower[a];
      while (x[i][a] < box_.lower[a]) x[i][a] += length;
      while (x[i][a] >= box_.upper[a]) x[i][a] -= length;
    }
  });
}

std::vector<Domain::FieldCopier> Domain::field_copiers(unsigned with_role, unsigned without_role) {
  std::vector<FieldCopier> copiers;
  ParticleStore::for_each_field([&](auto tag) {
    using F = decltype(tag);
    if ((F::roles & with_role) && !(F::roles & without_role)) copiers.push_back(make_copier<F>());
  });
  return copiers;
}

void Domain::build_ghosts(ParticleStore& store, double kernel_extent, unsigned not_read) {
  // The old ghosts stay until the new count is known, so that resizing to it zeroes only the
  // columns' growth, not every field of every ghost at each rebuild (the plan below reads owned
  // particles only; the ghost-role fields are then sent, and no other field of a ghost is read).
  const std::size_t n = store.n_owned();
  const auto& x = store.get<field::Position>();
  const auto& h = store.get<field::SmoothingLength>();

  // Each rank publishes two boxes: the bounding box of its owned particles, and the bounding box
  // of their kernel supports (x_j +- extent h_j). Particle i is needed on rank d when i's own
  // support reaches d's particles, or when i lies inside some support of d's particles; the two
  // boxes test both conservatively without a global h_max, which would copy the whole domain
  // whenever one particle has a large h (a blast's hot, rarefied centre).
  constexpr double inf = std::numeric_limits<double>::infinity();
  // The 13th entry is the rank's largest reach: it says how many periodic images to try.
  // Entries 0-2 and 6-8 are minima, 3-5, 9-11 and 12 maxima: exact in any order, so the threads'
  // boxes merge to the serial ones.
  using Boxes = std::array<double, 13>;
  auto is_lower = [](int a) { return a < 3 || (a >= 6 && a < 9); };
  const Boxes mine = parallel_reduce(
      n, Boxes{inf, inf, inf, -inf, -inf, -inf, inf, inf, inf, -inf, -inf, -inf, 0.0},
      [&](std::size_t i, Boxes& b) {
        const double reach = kernel_extent * h[i];
        b[12] = std::max(b[12], reach);
        for (int a = 0; a < 3; ++a) {
          b[a] = std::min(b[a], x[i][a]);
          b[3 + a] = std::max(b[3 + a], x[i][a]);
          b[6 + a] = std::min(b[6 + a], x[i][a] - reach);
          b[9 + a] = std::max(b[9 + a], x[i][a] + reach);
        }
      },
      [&](Boxes& total, const Boxes& b) {
        for (int a = 0; a < 13; ++a) total[a] = is_lower(a) ? std::min(total[a], b[a]) : std::max(total[a], b[a]);
      });
  std::vector<double> all(13 * static_cast<std::size_t>(size_));
  MPI_Allgather(mine.data(), 13, MPI_DOUBLE, all.data(), 13, MPI_DOUBLE, comm_);
  double largest_reach = 0.0;
  for (int r = 0; r < size_; ++r) largest_reach = std::max(largest_reach, all[13 * static_cast<std::size_t>(r) + 12]);

  // Periodic images to try: each periodic axis contributes {-K L, ..., 0, ..., +K L}. Two
  // particles inside the box are less than L apart along the axis, so an image k L away can be
  // within `reach` only for |k| < reach / L + 1: K = 1 unless the reach exceeds the box width (a
  // search skin on top of a support close to the width).
  std::vector<Vec3> shifts{Vec3::Zero()};
  for (int a = 0; a < 3; ++a) {
    if (!box_.periodic[a]) continue;
    const double length = box_.upper[a] - box_.lower[a];
    const int images = std::max(1, static_cast<int>(std::ceil(largest_reach / length)));
    std::vector<Vec3> extended;
    for (const auto& s : shifts) {
      for (int k = -images; k <= images; ++k) {
        Vec3 t = s;
        t[a] += k * length;
        extended.push_back(t);
      }
    }
    shifts = std::move(extended);
  }

  // The plan's vectors keep their storage between rebuilds: freed and grown again, each rebuild
  // would return its megabytes to the system and page-fault them back in (the shock tube has 4
  // ghosts per owned particle).
  send_index_.resize(size_);
  send_shift_.resize(size_);
  for (int r = 0; r < size_; ++r) {
    send_index_[r].clear();
    send_shift_[r].clear();
  }
  for (int dest = 0; dest < size_; ++dest) {
    const double* b = &all[13 * static_cast<std::size_t>(dest)];
    if (b[0] > b[3]) continue;  // that rank owns nothing
    const Vec3 lo(b[0], b[1], b[2]), hi(b[3], b[4], b[5]);
    const Vec3 support_lo(b[6], b[7], b[8]), support_hi(b[9], b[10], b[11]);
    for (const auto& shift : shifts) {
      if (dest == rank_ && shift.isZero()) continue;
      // Whole images that no particle can be picked for: the rank's own box, shifted, is beyond
      // its largest reach from their box and outside their supports' box. Most of a periodic box's
      // 26 images are, and each would be a pass over every particle. The margin (a millionth of
      // the reach) covers the rounding of the shifted coordinates, so no pick is ever skipped.
      if (n > 0) {
        const Vec3 my_lo = Vec3(mine[0], mine[1], mine[2]) + shift, my_hi = Vec3(mine[3], mine[4], mine[5]) + shift;
        const double margin = 1e-6 * mine[12];
        double gap2 = 0.0;
        bool meets_support = true;
        for (int a = 0; a < 3; ++a) {
          const double gap = std::max({lo[a] - my_hi[a], 0.0, my_lo[a] - hi[a]});
          gap2 += gap * gap;
          meets_support = meets_support && my_hi[a] >= support_lo[a] - margin && my_lo[a] <= support_hi[a] + margin;
        }
        const double reach_bound = mine[12] * (1.0 + 1e-6);
        if (gap2 > reach_bound * reach_bound && !meets_support) continue;
      }
      // Threads test contiguous blocks of particles; the blocks' picks are appended in block
      // order, so the plan (and the ghosts' order) is the one a single thread makes.
      const int threads = threads_for(n, 4096);
      std::vector<std::vector<std::uint32_t>>& picked = picked_;
      if (picked.size() < static_cast<std::size_t>(threads)) picked.resize(static_cast<std::size_t>(threads));
      parallel_region(threads, [&](int t) {
        const Block block = block_of(n, t, threads);
        auto& mine = picked[static_cast<std::size_t>(t)];
        // Without branches: every particle is written to the next free place, which advances only
        // for a pick (a few percent of the particles, at the rank's faces: a coin toss for the
        // branch predictor, which made this loop a tenth of a Sedov step on 2 ranks).
        mine.resize(block.end - block.begin);
        std::size_t count = 0;
        for (std::size_t i = block.begin; i < block.end; ++i) {
          const Vec3 xi = x[i] + shift;
          const double reach = kernel_extent * h[i];
          const bool reaches_them = squared_distance_to_box(xi, lo, hi) < reach * reach;
          const bool inside_their_support = squared_distance_to_box(xi, support_lo, support_hi) == 0.0;
          mine[count] = static_cast<std::uint32_t>(i);
          count += static_cast<std::size_t>(reaches_them | inside_their_support);
        }
        mine.resize(count);
      });
      for (const auto& block : std::span(picked).first(static_cast<std::size_t>(threads))) {
        send_index_[dest].insert(send_index_[dest].end(), block.begin(), block.end());
        send_shift_[dest].insert(send_shift_[dest].end(), block.size(), shift);
      }
    }
  }

  std::vector<int> send_count(size_);
  for (int r = 0; r < size_; ++r) send_count[r] = static_cast<int>(send_index_[r].size());
  recv_count_.assign(size_, 0);
  MPI_Alltoall(send_count.data(), 1, MPI_INT, recv_count_.data(), 1, MPI_INT, comm_);
  ghost_sources_total_ = std::accumulate(recv_count_.begin(), recv_count_.end(), std::size_t{0});
  store.resize_ghosts(ghost_sources_total_);
  exchange(store, field_copiers(role::ghost, not_read));
}

std::vector<std::uint32_t> Domain::self_image_owners() const {
  std::vector<std::uint32_t> owners;
  self_image_owners(owners);
  return owners;
}

void Domain::self_image_owners(std::vector<std::uint32_t>& owners) const {
  owners.clear();
  if (send_index_.empty() || send_index_[rank_].empty()) return;
  owners.assign(ghost_sources_total_, 0xffffffffu);
  // Ghosts are stored by source rank in rank order; those from this rank follow the send list.
  std::size_t first = 0;
  for (int r = 0; r < rank_; ++r) first += static_cast<std::size_t>(recv_count_[r]);
  for (std::size_t k = 0; k < send_index_[rank_].size(); ++k) owners[first + k] = send_index_[rank_][k];
}

void Domain::refresh_ghosts(ParticleStore& store, unsigned not_read) {
  if (store.n_ghost() != ghost_sources_total_)
    throw std::logic_error("refresh_ghosts: the store's ghosts are not those of the last build_ghosts");
  // Mass, ids and material stay as the build sent them (role::constant).
  exchange(store, field_copiers(role::ghost, role::constant | not_read));
}

Domain::HaloLayout Domain::halo_layout(std::size_t n_owned, std::size_t record, bool reverse) const {
  HaloLayout l;
  l.send_bytes.resize(size_);
  l.send_offset.resize(size_);
  l.recv_bytes.resize(size_);
  l.recv_offset.resize(size_);
  l.first_ghost_of.resize(size_);
  std::size_t ghosts_before = n_owned;
  for (int r = 0; r < size_; ++r) {
    l.first_ghost_of[r] = ghosts_before;
    ghosts_before += recv_count_[r];
    const bool remote = r != rank_;
    const std::size_t to_owners = remote ? send_index_[r].size() : 0;  // records of this rank's particles
    const std::size_t to_ghosts = remote ? static_cast<std::size_t>(recv_count_[r]) : 0;  // of its ghosts from r
    l.send_offset[r] = static_cast<int>(l.total_send);
    l.send_bytes[r] = static_cast<int>((reverse ? to_ghosts : to_owners) * record);
    l.total_send += l.send_bytes[r];
    l.recv_offset[r] = static_cast<int>(l.total_recv);
    l.recv_bytes[r] = static_cast<int>((reverse ? to_owners : to_ghosts) * record);
    l.total_recv += l.recv_bytes[r];
  }
  return l;
}

void Domain::exchange(ParticleStore& store, const std::vector<FieldCopier>& copiers) {
  std::size_t record = 0;
  for (const auto& c : copiers) record += c.bytes;

  // Ghosts are stored by source rank in rank order. The rank's own periodic images are copied
  // straight from their owners, field by field; only the other ranks' records go through the
  // buffers (in a narrow periodic box the own images are most of the halo, and packing, MPI's copy
  // to itself and unpacking were three passes over them).
  const HaloLayout layout = halo_layout(store.n_owned(), record, false);
  const auto& [send_bytes, send_offset, recv_bytes, recv_offset, first_ghost_of, total_send, total_recv] = layout;
  // Grown, never shrunk: a rebuild's records are larger than a refresh's, and growing again would
  // zero the growth at every rebuild.
  if (halo_send_.size() < total_send) halo_send_.resize(total_send);
  if (halo_recv_.size() < total_recv) halo_recv_.resize(total_recv);
  std::vector<char>& send_buffer = halo_send_;
  std::vector<char>& recv_buffer = halo_recv_;
  // Every record has a fixed place in the buffers, so packing and unpacking split over threads.
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) continue;
    char* base = send_buffer.data() + send_offset[r];
    parallel_for(send_index_[r].size(), [&](std::size_t k) {
      const std::size_t i = send_index_[r][k];
      char* out = base + k * record;
      for (const auto& c : copiers) {
        const char* source = static_cast<const char*>(c.column(store)) + i * c.bytes;
        if (c.is_position) {
          const Vec3 shifted = *reinterpret_cast<const Vec3*>(source) + send_shift_[r][k];
          std::memcpy(out, shifted.data(), sizeof(Vec3));  // the position copier is one Vec3
        } else {
          copy_field(out, source, c.bytes);
        }
        out += c.bytes;
      }
    });
  }
  if (rank_ < static_cast<int>(send_index_.size()) && !send_index_[rank_].empty()) {
    const auto& own = send_index_[rank_];
    const auto& shift = send_shift_[rank_];
    const std::size_t first = first_ghost_of[rank_];
    for (const auto& c : copiers) {
      char* column = static_cast<char*>(c.column(store));
      if (c.is_position) {
        Vec3* x = reinterpret_cast<Vec3*>(column);
        parallel_for(own.size(), [&](std::size_t k) { x[first + k] = x[own[k]] + shift[k]; });
      } else {
        const std::size_t bytes = c.bytes;
        parallel_for(own.size(), [&](std::size_t k) { copy_field(column + (first + k) * bytes, column + own[k] * bytes, bytes); });
      }
    }
  }
  MPI_Alltoallv(send_buffer.data(), send_bytes.data(), send_offset.data(), MPI_BYTE, recv_buffer.data(),
                recv_bytes.data(), recv_offset.data(), MPI_BYTE, comm_);
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) continue;
    const char* base = recv_buffer.data() + recv_offset[r];
    const std::size_t first = first_ghost_of[r];
    parallel_for(recv_count_[r], [&](std::size_t k) {
      const char* in = base + k * record;
      const std::size_t ghost = first + k;
      for (const auto& c : copiers) {
        copy_field(static_cast<char*>(c.column(store)) + ghost * c.bytes, in, c.bytes);
        in += c.bytes;
      }
    });
  }
}

void Domain::return_ghost_sums(std::size_t n_owned, void* sums, std::size_t bytes, void (*merge)(void*, const void*)) {
  // The halo's counts with the directions swapped: what a rank received as ghosts from rank r it
  // sends back to r, and what it sent to r comes back.
  const HaloLayout layout = halo_layout(n_owned, bytes, true);
  const auto& [send_bytes, send_offset, recv_bytes, recv_offset, first_ghost_of, total_send, total_recv] = layout;
  if (return_send_.size() < total_send) return_send_.resize(total_send);
  if (return_recv_.size() < total_recv) return_recv_.resize(total_recv);
  char* slots = static_cast<char*>(sums);
  for (int r = 0; r < size_; ++r) {
    if (send_bytes[r] > 0)
      std::memcpy(return_send_.data() + send_offset[r], slots + first_ghost_of[r] * bytes, static_cast<std::size_t>(send_bytes[r]));
  }
  MPI_Alltoallv(return_send_.data(), send_bytes.data(), send_offset.data(), MPI_BYTE, return_recv_.data(),
                recv_bytes.data(), recv_offset.data(), MPI_BYTE, comm_);
  // In one fixed order: a particle sent to several ranks, or as several images to one, gets its
  // returns added one after the other, the same way at every step and in every rerun.
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) continue;
    const char* in = return_recv_.data() + recv_offset[r];
    const auto& sent = send_index_[r];
    for (std::size_t k = 0; k < sent.size(); ++k) merge(slots + sent[k] * bytes, in + k * bytes);
  }
}

}  // namespace deflect::solver
