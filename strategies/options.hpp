#pragma once
// A strategy's own options, declared once beside the strategy (its OptionSchema) and named in its
// registry entry. The command line's flags, the benchmark cases' names, the result files' `params`
// and the report's labels are all derived from these declarations, so that a new knob costs its
// strategy, its declaration and a test.
#include <map>
#include <string>
#include <vector>

namespace collide {

/// One option a strategy declares.
struct OptionSpec {
  std::string name;                  ///< the flag without its dashes (`stack-depth`); the key in `params`
  std::string help;                  ///< one line for --help and `collide list --options`
  std::string default_value;         ///< as given on the command line
  std::vector<std::string> choices;  ///< the values it takes; empty: an integer from `min` to `max`
  long long min = 0, max = 0;
  std::string case_key;  ///< its key in benchmark case names (`/layout:warp`); empty: `name`

  const std::string& key() const { return case_key.empty() ? name : case_key; }
  /// What it takes, for messages: "auto, 1, 5 or 32", "an integer from 1 to 64".
  std::string domain() const;
  /// Whether `value` is one of the values it takes.
  bool accepts(const std::string& value) const;
};

using OptionSchema = std::vector<OptionSpec>;

/// Option values by name, as given (command line, benchmark case): strings, as typed.
using GivenOptions = std::map<std::string, std::string>;

/// A strategy's options resolved against its schema: every declared option with its value, given
/// or default. Construction throws UnsupportedError, naming the strategy, the option and what it
/// takes, for a value outside its domain; options the schema does not declare are left to the
/// other phase (check_options_known).
class OptionValues {
 public:
  OptionValues() = default;
  OptionValues(const OptionSchema& schema, const GivenOptions& given, const std::string& strategy);
  const std::string& text(const std::string& name) const;
  long long integer(const std::string& name) const;
  /// An on/off option's value.
  bool on(const std::string& name) const { return text(name) == "on"; }
  /// Every declared option with its value, in name order.
  const GivenOptions& all() const { return values_; }

 private:
  std::string strategy_;
  GivenOptions values_;
};

/// `sweep-axis`, declared alike by every sweep strategy.
const OptionSpec& sweep_axis_option();

/// The axis a sweep strategy's resolved options give: 0, 1, 2, or -1 for the largest spread.
int sweep_axis_of(const OptionValues& values);

/// `large-boxes`, declared alike by the cell sweeps: `apart` leaves the few largest boxes out of the
/// grid and tests them directly (cell_sweep.hpp, large_boxes), `in-grid` sizes the columns for them.
const OptionSpec& large_boxes_option();
bool large_boxes_apart(const OptionValues& values);

/// `threads`, declared alike by the CPU strategies that run on several cores: how many, 0 (the
/// default) for every hardware thread. Their pairs are the same for any count.
const OptionSpec& threads_option();

/// The threads a strategy's resolved options give, 0 resolved to hardware_threads().
int threads_of(const OptionValues& values);

/// The threads `given` asks of a strategy that declares `threads` (its default where not given),
/// resolved as threads_of does: for work around the strategies (the pipeline's own).
int threads_given(const GivenOptions& given);

/// This machine's hardware threads (at least 1).
int hardware_threads();

}  // namespace collide
