#pragma once
// `grainpile keys`: the configuration schema as text or as the Markdown key reference.
#include <string>

#include <CLI/CLI.hpp>

namespace grainpile::app {

/// One key a paragraph: name, type, default, allowed values, meaning.
std::string keysText();

/// The key reference page (docs/keys.md): every key, the renamed keys, the presets.
std::string keysMarkdown();

/// Adds the `keys` subcommand.
void addKeysCommand(CLI::App& app);

}  // namespace grainpile::app
