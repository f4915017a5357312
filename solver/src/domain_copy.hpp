#pragma once
// What the domain layer's files share: the copy of one field's record (domain.cpp's halo,
// domain_partition.cpp's migration).
#include <cstddef>
#include <cstring>

namespace deflect::solver::detail {

/// memcpy of one field's record: the sizes the fields have (a double, a 3-vector, a 6-component
/// tensor, a 3x3 matrix, ...) as compile-time copies, which the compiler inlines; a run-time size
/// is a library call per field per ghost, a tenth of a step in a narrow periodic box.
inline void copy_field(void* to, const void* from, std::size_t bytes) {
  switch (bytes) {
    case 1: std::memcpy(to, from, 1); return;
    case 4: std::memcpy(to, from, 4); return;
    case 8: std::memcpy(to, from, 8); return;
    case 24: std::memcpy(to, from, 24); return;
    case 48: std::memcpy(to, from, 48); return;
    case 72: std::memcpy(to, from, 72); return;
    default: std::memcpy(to, from, bytes); return;
  }
}

}  // namespace deflect::solver::detail
