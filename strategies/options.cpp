#include "strategies/options.hpp"

#include <algorithm>
#include <charconv>
#include <thread>

#include "collide/error.hpp"

namespace collide {

namespace {

bool parse_integer(const std::string& text, long long& out) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end && !text.empty();
}

}  // namespace

std::string OptionSpec::domain() const {
  if (choices.empty()) return "an integer from " + std::to_string(min) + " to " + std::to_string(max);
  std::string s;
  for (std::size_t i = 0; i < choices.size(); ++i)
    s += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + choices[i];
  return s;
}

bool OptionSpec::accepts(const std::string& value) const {
  if (!choices.empty()) return std::find(choices.begin(), choices.end(), value) != choices.end();
  long long v = 0;
  return parse_integer(value, v) && v >= min && v <= max;
}

OptionValues::OptionValues(const OptionSchema& schema, const GivenOptions& given, const std::string& strategy)
    : strategy_(strategy) {
  for (const OptionSpec& spec : schema) {
    const auto it = given.find(spec.name);
    const std::string& value = it == given.end() ? spec.default_value : it->second;
    if (!spec.accepts(value))
      throw UnsupportedError(strategy + ": --" + spec.name + " is " + spec.domain() + ", not '" + value + "'");
    values_[spec.name] = value;
  }
}

const std::string& OptionValues::text(const std::string& name) const {
  const auto it = values_.find(name);
  // A strategy reads only what its own schema declares: anything else is a programming error.
  if (it == values_.end()) throw std::logic_error(strategy_ + " reads option '" + name + "' it does not declare");
  return it->second;
}

long long OptionValues::integer(const std::string& name) const {
  long long v = 0;
  if (!parse_integer(text(name), v))
    throw std::logic_error(strategy_ + ": option '" + name + "' is no integer: " + text(name));
  return v;
}

const OptionSpec& sweep_axis_option() {
  static const OptionSpec spec{"sweep-axis",
                               "sweep strategies: the axis swept, 0, 1, 2, or -1 for the largest spread",
                               "-1",
                               {"-1", "0", "1", "2"}};
  return spec;
}

int sweep_axis_of(const OptionValues& values) { return int(values.integer("sweep-axis")); }

const OptionSpec& large_boxes_option() {
  static const OptionSpec spec{"large-boxes",
                               "cell sweeps and gpu-lbvh: apart (the few largest boxes left out of the grid or the "
                               "tree's walks and tested against every box directly, so that a floor or container "
                               "neither widens every column nor walks most of the tree from one thread) or in-grid "
                               "(kept with the rest: the columns as wide as the largest box, its leaf walked)",
                               "apart",
                               {"apart", "in-grid"}};
  return spec;
}

bool large_boxes_apart(const OptionValues& values) { return values.text("large-boxes") == "apart"; }

const OptionSpec& threads_option() {
  static const OptionSpec spec{"threads",
                               "CPU strategies: the threads a frame runs on, 0 for every hardware thread (the same "
                               "pairs for any count)",
                               "0",
                               {},
                               0,
                               1024};
  return spec;
}

int hardware_threads() { return int(std::max(1u, std::thread::hardware_concurrency())); }

namespace {

int resolved_threads(long long given) { return given > 0 ? int(given) : hardware_threads(); }

}  // namespace

int threads_of(const OptionValues& values) { return resolved_threads(values.integer("threads")); }

int threads_given(const GivenOptions& given) {
  const auto it = given.find(threads_option().name);
  const std::string& text = it == given.end() ? threads_option().default_value : it->second;
  long long v = 0;
  return resolved_threads(parse_integer(text, v) ? v : 0);
}

}  // namespace collide
