#pragma once
// Internal to the run layer: how the particle store's typed columns map onto the snapshot writer's
// float64 / int64 datasets, for checkpoints (every role::restart field) and snapshots (role::output).
#include "deflect/solver/output.hpp"
#include "deflect/solver/particles.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace deflect::solver::run {

// How a field's value type maps onto float64 components (or one int64 column).
template <class T>
struct is_std_array : std::false_type {};
template <std::size_t N>
struct is_std_array<std::array<double, N>> : std::true_type {};

template <class T>
concept EigenDoubleMatrix = requires {
  typename T::Scalar;
  T::SizeAtCompileTime;
} && std::is_same_v<typename T::Scalar, double> && (T::SizeAtCompileTime > 0);

template <class T>
constexpr int components_of() {
  if constexpr (std::is_same_v<T, double>) return 1;
  else if constexpr (is_std_array<T>::value) return static_cast<int>(std::tuple_size_v<T>);
  else if constexpr (EigenDoubleMatrix<T>) return static_cast<int>(T::SizeAtCompileTime);
  else return 0;
}

template <class T>
inline double component(const T& value, int k) {
  if constexpr (std::is_same_v<T, double>) return value;
  else if constexpr (is_std_array<T>::value) return value[static_cast<std::size_t>(k)];
  else return value.data()[k];
}

template <class T>
void set_component(T& value, int k, double x) {
  if constexpr (std::is_same_v<T, double>) value = x;
  else if constexpr (is_std_array<T>::value) value[static_cast<std::size_t>(k)] = x;
  else value.data()[k] = x;
}

template <class T>
constexpr bool is_integer_field() {
  return std::is_integral_v<T>;
}

// The snapshot format stores 1, 3, 6 or 9 components per dataset; any other width is split into
// scalar datasets "<name>.<k>".
inline bool stored_whole(int components) { return components == 1 || components == 3 || components == 6 || components == 9; }

template <class F>
void check_field_type() {
  using T = typename F::type;
  static_assert(is_integer_field<T>() || components_of<T>() > 0,
                "checkpoint.cpp: a restart field's type must be an integer, double, std::array<double, N> or a "
                "fixed-size Eigen double matrix");
}

/// Owned values of the fields whose roles intersect `role_mask` (GlobalId excluded: it is the id column),
/// flattened; views() point into this object, so keep it alive while they are used.
struct FlatFields {
  std::vector<std::vector<double>> real_values;
  std::vector<std::string> real_names, real_units;
  std::vector<int> real_components;
  std::vector<std::vector<std::int64_t>> integer_values;
  std::vector<std::string> integer_names;

  std::vector<output::FieldView> views() const {
    std::vector<output::FieldView> out;
    for (std::size_t f = 0; f < real_values.size(); ++f)
      out.push_back({real_names[f], real_units[f], real_components[f], real_values[f]});
    return out;
  }
  std::vector<output::IntFieldView> int_views() const {
    std::vector<output::IntFieldView> out;
    for (std::size_t f = 0; f < integer_values.size(); ++f) out.push_back({integer_names[f], integer_values[f]});
    return out;
  }
};

template <class F>
constexpr bool selected(unsigned role_mask) {
  return (F::roles & role_mask) != 0u && !std::is_same_v<F, field::GlobalId>;
}

inline FlatFields flatten_fields(const ParticleStore& store, unsigned role_mask) {
  FlatFields flat;
  const std::size_t n = store.n_owned();
  ParticleStore::for_each_field([&](auto tag) {
    using F = decltype(tag);
    using T = typename F::type;
    if (!selected<F>(role_mask)) return;
    check_field_type<F>();
    const auto& column = store.get<F>();
    if constexpr (is_integer_field<T>()) {
      flat.integer_values.emplace_back(column.begin(), column.begin() + static_cast<std::ptrdiff_t>(n));
      flat.integer_names.emplace_back(F::name);
    } else {
      constexpr int width = components_of<T>();
      const int datasets = stored_whole(width) ? 1 : width;
      const int per_dataset = stored_whole(width) ? width : 1;
      for (int d = 0; d < datasets; ++d) {
        std::vector<double> values(n * per_dataset);
        for (std::size_t i = 0; i < n; ++i)
          for (int k = 0; k < per_dataset; ++k) values[i * per_dataset + k] = component(column[i], d * per_dataset + k);
        flat.real_values.push_back(std::move(values));
        flat.real_names.push_back(datasets == 1 ? std::string(F::name) : std::string(F::name) + "." + std::to_string(d));
        flat.real_units.emplace_back(F::unit);
        flat.real_components.push_back(per_dataset);
      }
    }
  });
  return flat;
}

}  // namespace deflect::solver::run
