#include "io/materials.hpp"

#include "io/case_schema.hpp"
#include "io/config_reader.hpp"

namespace breakup::io {

std::vector<std::string> material_keys() {
  std::vector<std::string> keys;
  for (const SchemaKey& key : material_schema()) keys.emplace_back(key.path);
  return keys;
}

MaterialLibrary load_materials(const std::filesystem::path& file) {
  const auto document = ConfigDocument::load(file.string());
  document->use_schema(material_schema());
  MaterialLibrary library;
  for (const auto& [name, table] : document->root().named_tables("<material>")) {
    engine::Material material;
    material.name = name;
    material.density_kg_m3 = table.number("density_kg_m3", Interval::positive());
    material.cp_J_kgK_by_K =
        table.ascending_pairs("cp_J_kgK_by_K", Interval::positive(), Interval::positive());
    material.emissivity_by_K =
        table.ascending_pairs("emissivity_by_K", Interval::positive(), Interval{0.0, 1.0, true, false});
    material.melt_temperature_K = table.number("melt_temperature_K", Interval::positive());
    material.latent_heat_J_kg = table.number("latent_heat_J_kg", Interval::positive());
    library.emplace(name, std::move(material));
  }
  if (library.empty()) throw InputError(file.string(), 0, 0, "", "the material library defines no material");
  document->reject_unread_keys();
  return library;
}

}  // namespace breakup::io
