#include "deflect/solver/materials/material.hpp"

namespace deflect::solver {

Material material_from_json(ConfigSection s) {
  Material material;
  material.name = s.text("name", "material");
  if (!s.has("eos")) s.fail("eos", "an EOS object, e.g. {\"type\": \"tillotson\", \"material\": \"sio2\"}");
  auto eos_section = s.section("eos");
  material.eos = EosRegistry::instance().create(eos_section);
  material.strength = strength_from_json(s.section("strength"));
  material.damage = damage_from_json(s.section("damage"));
  double c_s0 = 0.0;
  if (material.eos->reference_density() > 0.0) c_s0 = material.eos->reference_sound_speed();
  material.porosity = porosity_from_json(s.section("porosity"), c_s0);
  s.finish();
  return material;
}

nlohmann::json to_json(const Material& m) {
  nlohmann::json out;
  out["name"] = m.name;
  out["eos"] = {{"type", m.eos ? m.eos->name() : "none"}};
  out["strength"] = m.strength ? m.strength->to_json() : nlohmann::json{{"model", "none"}};
  out["damage"] = m.damage ? m.damage->to_json() : nlohmann::json{{"model", "none"}};
  out["porosity"] = m.porosity ? m.porosity->to_json() : nlohmann::json{{"model", "none"}};
  return out;
}

}  // namespace deflect::solver
