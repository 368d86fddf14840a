// Configurations: loadConfig (preset < file < "key=value" overrides) as `grainpile run` builds
// them, the schema's keys, the presets, the run budget.
#include <pybind11/stl.h>

#include "common.hpp"
#include "config_keys.hpp"
#include "config_presets.hpp"
#include "config_schema.hpp"
#include "run_command.hpp"

namespace grainpile::python {

namespace {

py::dict keyEntry(const app::KeySpec& k) {
  py::dict d;
  d["key"] = k.key;
  d["type"] = app::typeName(k.type);
  d["unit"] = k.unit;
  d["allowed"] = k.allowed();
  d["choices"] = k.choices;
  py::list models;
  for (ModelType t : k.models) models.append(py::str(modelName(t)));
  d["model"] = k.models.empty() ? py::object(py::none()) : py::object(models);
  d["help"] = k.help;
  d["default"] = toPython(app::builtInDefault(k, k.models.empty() ? ModelType::A : k.models.front()));
  d["default_model_b"] = toPython(app::builtInDefault(k, k.models.empty() ? ModelType::B : k.models.front()));
  return d;
}

}  // namespace

void bindConfig(py::module_& m) {
  py::class_<Config>(m, "NativeConfig", "A validated run configuration (RunConfig); see grainpile.Config")
      .def_property_readonly("resolved", [](const Config& c) { return toPython(c.run.resolved); },
                             "every key with the value used, as summary.json records it under \"config\"")
      .def_property_readonly("preset", [](const Config& c) { return c.run.preset; })
      .def_property_readonly("seed", [](const Config& c) { return c.run.seed; })
      .def("check_budget", [](const Config& c, const std::string& flag) { app::checkBudget(c.run, flag); },
           py::arg("allow_flag"))
      .def("budget", [](const Config& c) {
        py::list out;
        for (const app::BudgetItem& b : app::runBudget(c.run)) {
          py::dict d;
          d["what"] = b.what;
          d["formula"] = b.formula;
          d["keys"] = b.keys;
          d["value"] = b.value;
          d["limit"] = b.limit;
          out.append(d);
        }
        return out;
      });

  m.def("default_preset", []() { return app::RunOptions{}.preset; }, "the preset `grainpile run` uses without --preset");
  m.def(
      "load_config",
      [](const std::string& preset, const std::optional<std::string>& file, const std::vector<std::string>& sets) {
        return Config{app::loadConfig(preset, file, sets)};
      },
      py::arg("preset"), py::arg("file"), py::arg("sets"),
      "loadConfig: the preset, overlaid by the TOML file (if any) and by each \"key=value\" (TOML syntax)");
  m.def(
      "load_config_text",
      [](const std::string& preset, const std::string& text, const std::string& name, const std::vector<std::string>& sets) {
        return Config{app::loadConfigText(preset, text, name, sets)};
      },
      py::arg("preset"), py::arg("text"), py::arg("name"), py::arg("sets"));
  m.def(
      "config_from_resolved", [](py::handle resolved) { return Config{app::configFromResolved(toJson(resolved))}; },
      py::arg("resolved"), "the configuration a resolved configuration (summary.json \"config\") describes");
  m.def("preset_names", &app::presetNames);
  m.def(
      "preset_text", [](const std::string& name) {
        const auto it = app::presets().find(name);
        if (it == app::presets().end()) throw py::key_error(name);
        return it->second;
      },
      py::arg("name"));
  m.def("keys", []() {
    py::list out;
    for (const app::KeySpec& k : app::schema()) out.append(keyEntry(k));
    return out;
  }, "every key of the schema (docs/keys.md)");
  m.def("keys_text", &app::keysText, "what `grainpile keys` prints");
  m.def("renamed_keys", []() {
    py::dict out;
    for (const app::RenamedKey& r : app::renamedKeys()) out[py::str(r.oldKey)] = r.newKey;
    return out;
  });
  m.def("suggest_key", &app::suggestKey, py::arg("unknown"));
}

}  // namespace grainpile::python
