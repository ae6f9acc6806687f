#pragma once
// A stage's option table (io/options.hpp) as its tool's flags: one flag per row, spelled from
// the key (--left-right-tau for left_right_tau; a Bool gets --key and --no-key), with the row's
// help, unit, names and the stage's default; a value is checked as the config's reader checks
// it, and refused as a usage error naming the flag.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "diastereo/io/options.hpp"

namespace diastereo::cli {

// One row as a flag: `current` is the default shown, `assign` sets a value of the row's type and
// returns what it must be when the value is out of range ("" when accepted).
void add_option_row(CLI::App& app, const io::OptionSpec& spec, const nlohmann::json& current,
                    std::function<std::string(const nlohmann::json&)> assign);

// Every row of `table` that is on the command line, bound to `target`, except the keys `skip`
// (those the tool spells otherwise or does not offer).
template <class O>
void add_options(CLI::App& app, const io::OptionTable<O>& table, O& target,
                 const std::vector<std::string>& skip = {}) {
  for (const io::OptionRow<O>& row : table.rows()) {
    if (!row.spec.on_command_line) continue;
    if (std::find(skip.begin(), skip.end(), row.spec.key) != skip.end()) continue;
    add_option_row(app, row.spec, row.get(target), [&row, &target](const nlohmann::json& v) {
      row.set(target, v);
      return row.valid(target) ? std::string() : row.spec.expected;
    });
  }
}

}  // namespace diastereo::cli
