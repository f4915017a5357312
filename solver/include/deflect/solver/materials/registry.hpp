#pragma once
// Material models chosen by name, like the EOS (EosRegistry): a material's "strength", "damage"
// and "porosity" sections name their model with "model" ("none" is always allowed and means no
// model); each model registers a reader of its own parameters. A new model is one add() call,
// and the error for an unknown name lists every registered one.
#include "deflect/solver/config.hpp"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace deflect::solver {

template <class Model, class... Context>
class ModelRegistry {
 public:
  /// Reads the model's parameters from its section (the "model" key already consumed).
  using Reader = std::function<std::unique_ptr<Model>(ConfigSection&, Context...)>;

  void add(const std::string& name, Reader reader) { readers_[name] = std::move(reader); }

  /// "none" first, then the registered names in alphabetical order.
  std::vector<std::string> names() const {
    std::vector<std::string> out{"none"};
    for (const auto& [name, reader] : readers_) out.push_back(name);
    return out;
  }

  /// The model the section names, or nullptr for "none" (the default). Refuses unknown keys.
  std::unique_ptr<Model> create(ConfigSection& section, Context... context) const {
    const std::string model = section.choice("model", "none", names());
    if (model == "none") {
      section.finish();
      return nullptr;
    }
    return readers_.at(model)(section, context...);
  }

 private:
  std::map<std::string, Reader> readers_;
};

}  // namespace deflect::solver
