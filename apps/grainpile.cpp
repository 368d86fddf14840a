// grainpile: the one command. Subcommands parse their strings, build validated parameters and
// hand them to the library. Exit codes: 0 success, 2 configuration or input error, 1 failure
// during the run.
#include <CLI/CLI.hpp>
#include <iostream>

#include "config_keys.hpp"
#include "ensemble_command.hpp"
#include "exit_code.hpp"
#include "fit_command.hpp"
#include "plot_command.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/version.hpp"
#include "run_command.hpp"

int main(int argc, char** argv) {
  CLI::App app{"grainpile: avalanche dynamics in tilted two-dimensional grain piles"};
  app.set_version_flag("--version", std::string(grainpile::kVersion) + " (" + grainpile::kGitRevision + ")");
  app.require_subcommand(0, 1);
  grainpile::app::addRunCommand(app);
  grainpile::app::addKeysCommand(app);
  addFitCommand(app);
  addPlotCommand(app);
  grainpile::app::addEnsembleCommand(app);
  try {
    app.parse(argc, argv);
    if (app.get_subcommands().empty()) {
      // `grainpile` alone: tell what it can do.
      std::cout << app.help();
      return 0;
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const grainpile::ConfigError& e) {
    std::cerr << "error: " << e.what() << std::endl;
    return 2;
  } catch (const grainpile::Error& e) {
    std::cerr << "error: " << e.what() << std::endl;
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << std::endl;
    return 1;
  }
  return grainpile::app::exitCode();
}
