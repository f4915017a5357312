#pragma once
// All of deflect's MPI lives here: the recursive-bisection partition, particle migration, the
// ghost halo (neighbouring ranks and periodic images alike) and global reductions. Physics code
// sees owned particles in [0, n_owned) and ghosts after them, and never calls MPI.
#include "deflect/solver/particles.hpp"

#include <mpi.h>

#include <array>
#include <span>
#include <cstdint>
#include <vector>

namespace deflect::solver {

struct BoundaryBox {
  std::array<bool, 3> periodic{false, false, false};
  Vec3 lower = Vec3::Zero();  // [m], meaningful on periodic axes
  Vec3 upper = Vec3::Zero();  // [m]
  bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }
};

/// Element-wise global sum / max of `values` over `comm` (in place): the reductions of code that
/// holds a communicator but no Domain (the impact diagnostics), kept in the domain layer so that
/// physics and diagnostics never call MPI themselves. Collective.
void global_sum(MPI_Comm comm, std::span<double> values);
void global_max(MPI_Comm comm, std::span<double> values);

class Domain {
 public:
  Domain(MPI_Comm comm, BoundaryBox box);

  int rank() const { return rank_; }
  int size() const { return size_; }
  MPI_Comm comm() const { return comm_; }
  const BoundaryBox& box() const { return box_; }

  /// Re-partitions owned particles by recursive coordinate bisection (equal counts, or with
  /// `weight_by_time_bin` equal work: each particle weighs 2^time_bin, its updates per base step),
  /// migrates them, and orders each rank's particles along a Morton curve. Drops ghosts. Collective.
  void balance(ParticleStore& store, bool weight_by_time_bin = false);

  /// Maps owned positions on periodic axes back into the box.
  void wrap_periodic(ParticleStore& store) const;

  /// Builds the halo: every particle within reach of another rank's owned particles (or of its
  /// own periodic images) is copied as a ghost, with all ghost-role fields. `kernel_extent`
  /// times the larger h of a pair is the reach (enlarged by the pair search's skin when the halo
  /// is to be reused). Fields with a role in `not_read` (role::solid_ghost, ...) are not sent:
  /// the ghosts' values of those are left as they were. Collective.
  void build_ghosts(ParticleStore& store, double kernel_extent, unsigned not_read = 0);

  /// Re-sends every ghost-role field that a step changes (not the role::constant ones: mass,
  /// ids, material) along the plan of the last build_ghosts: the same particles in the same
  /// order, positions shifted by the same periodic image. The halo of a reused pair list is
  /// refreshed this way; fields with a role in `not_read` are not. Collective.
  void refresh_ghosts(ParticleStore& store, unsigned not_read = 0);

  /// Re-sends the listed fields to the ghosts of the last build_ghosts (same particles, same
  /// order, positions shifted by the same periodic image). Collective.
  template <class... Fields>
  void update_ghosts(ParticleStore& store) {
    std::vector<FieldCopier> copiers{make_copier<Fields>()...};
    exchange(store, copiers);
  }

  /// The reverse of the halo, for pairs evaluated once across ranks (PairList::ghost_slots):
  /// `sums` holds an accumulator of `bytes` per owned particle and then per ghost of the last
  /// build_ghosts; each ghost copied from another rank sends its accumulator to that rank, which
  /// adds it into the accumulator of the particle it was copied from with merge(to, from), source
  /// ranks in rank order and each rank's records in the order of its send list (deterministic at a
  /// fixed layout). The rank's own periodic images carry no sums (they are mapped to their owners).
  /// Collective.
  void return_ghost_sums(std::size_t n_owned, void* sums, std::size_t bytes, void (*merge)(void*, const void*));

  /// Re-sends the ghost fields with role `with_role` and none in `not_read` (same plan as
  /// update_ghosts). Collective.
  void update_ghost_role(ParticleStore& store, unsigned with_role, unsigned not_read = 0) {
    exchange(store, field_copiers(with_role, not_read));
  }

  double min(double local) const;
  double max(double local) const;
  double sum(double local) const;
  std::int64_t sum(std::int64_t local) const;
  Vec3 sum(const Vec3& local) const;
  std::vector<double> sum(const std::vector<double>& local) const;

  /// Number of particles received as ghosts in the last build (for statistics).
  std::size_t ghost_count() const { return ghost_sources_total_; }
  /// Per ghost of the last build_ghosts: the owned index it is a periodic image of on this rank,
  /// or 0xffffffff (a copy from another rank). Empty if the rank holds no images of its own.
  std::vector<std::uint32_t> self_image_owners() const;
  /// The same into `owners`, whose storage is reused (empty: no images).
  void self_image_owners(std::vector<std::uint32_t>& owners) const;

 private:
  struct FieldCopier {
    std::size_t bytes;
    bool is_position;
    void* (*column)(ParticleStore&);  // points to the first element of the field's vector
  };
  template <class F>
  static FieldCopier make_copier() {
    return {sizeof(typename F::type), std::is_same_v<F, field::Position>,
            [](ParticleStore& s) -> void* { return s.get<F>().data(); }};
  }
  void exchange(ParticleStore& store, const std::vector<FieldCopier>& copiers);
  /// The MPI_Alltoallv counts and offsets of one `record` per remote particle of the last
  /// build_ghosts' plan: forward, each rank's send list to the ghosts; `reverse`, the ghosts back to
  /// the ranks they came from. And where each source rank's ghosts start in the store.
  struct HaloLayout {
    std::vector<int> send_bytes, send_offset, recv_bytes, recv_offset;
    std::vector<std::size_t> first_ghost_of;
    std::size_t total_send = 0, total_recv = 0;
  };
  HaloLayout halo_layout(std::size_t n_owned, std::size_t record, bool reverse) const;
  /// Copiers of every field with some role of `with_role` and none of `without_role`.
  static std::vector<FieldCopier> field_copiers(unsigned with_role, unsigned without_role = 0);
  void migrate(ParticleStore& store, const std::vector<int>& destination);
  void sort_along_morton_curve(ParticleStore& store);

  MPI_Comm comm_;
  int rank_ = 0;
  int size_ = 1;
  BoundaryBox box_;

  // The halo plan of the last build_ghosts.
  std::vector<std::vector<std::uint32_t>> send_index_;  // per destination rank
  std::vector<std::vector<Vec3>> send_shift_;           // periodic image shift per sent particle
  std::vector<std::vector<std::uint32_t>> picked_;      // build_ghosts' per-thread picks, kept between calls
  std::vector<int> recv_count_;                         // per source rank
  std::vector<char> halo_send_, halo_recv_;             // exchange()'s and migrate()'s buffers, kept between calls (no zeroing per step)
  std::vector<char> return_send_, return_recv_;         // return_ghost_sums()'s buffers, kept likewise
  std::vector<std::size_t> migrate_place_;              // migrate(): each leaver's record offset in the send buffer
  std::vector<std::size_t> migrate_kept_;               // migrate(): the stayers after the first leaver
  std::size_t ghost_sources_total_ = 0;
  // balance()'s scratch, kept between re-partitions.
  std::vector<int> balance_group_lo_, balance_group_hi_;
  std::vector<std::uint64_t> morton_key_;
  std::vector<std::size_t> morton_order_;
};

}  // namespace deflect::solver
