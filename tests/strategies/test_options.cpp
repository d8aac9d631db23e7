// The strategies' option schemas: one meaning per name across the registry, values checked against
// their domain with one clear error, defaults resolved, options that neither chosen strategy
// declares refused by the pipeline, and benchmark names and params made from the declarations.
#include <gtest/gtest.h>

#include <set>

#include "bench/bench.hpp"
#include "collide/error.hpp"
#include "pipeline/pipeline.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

const OptionSpec kLayout{.name = "layout-test",
                         .help = "a test's choice",
                         .default_value = "auto",
                         .choices = {"auto", "warp", "thread"},
                         .case_key = "layout"};
const OptionSpec kDepth{.name = "depth-test", .help = "a test's integer", .default_value = "32", .min = 1, .max = 64};

TEST(Options, ValuesResolveToTheirDefaultsAndRefuseWhatTheirDomainLacks) {
  const OptionSchema schema = {kLayout, kDepth};
  const OptionValues defaults(schema, {}, "s");
  EXPECT_EQ(defaults.text("layout-test"), "auto");
  EXPECT_EQ(defaults.integer("depth-test"), 32);
  const OptionValues given(schema, {{"depth-test", "8"}, {"elsewhere", "x"}}, "s");
  EXPECT_EQ(given.integer("depth-test"), 8);
  EXPECT_EQ(given.all().size(), 2u) << "an option the schema does not declare is the other phase's";
  for (const char* bad : {"0", "65", "8x", "", "-1"}) {
    try {
      OptionValues(schema, {{"depth-test", bad}}, "s");
      ADD_FAILURE() << "took depth " << bad;
    } catch (const UnsupportedError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("s: --depth-test is an integer from 1 to 64, not '"), std::string::npos) << what;
    }
  }
  try {
    OptionValues(schema, {{"layout-test", "wrap"}}, "s");
    ADD_FAILURE();
  } catch (const UnsupportedError& e) {
    EXPECT_NE(std::string(e.what()).find("auto, warp or thread, not 'wrap'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(defaults.text("undeclared"), std::logic_error);
}

TEST(Options, EveryDeclarationIsWholeAndOneNameMeansOneThing) {
  // declared_options throws where two strategies declare one name differently.
  const std::vector<DeclaredOption> declared = declared_options();
  std::set<std::string> names;
  for (const DeclaredOption& d : declared) {
    EXPECT_TRUE(names.insert(d.spec.name).second) << d.spec.name;
    EXPECT_FALSE(d.spec.help.empty()) << d.spec.name;
    EXPECT_TRUE(d.spec.accepts(d.spec.default_value)) << d.spec.name << "'s default is outside its domain";
    EXPECT_FALSE(d.strategies.empty());
  }
  // Every strategy's defaults resolve, so that it is made without any option given.
  for (const auto& s : broad_strategies()) EXPECT_NO_THROW(OptionValues(s.options, {}, s.name)) << s.name;
  for (const auto& s : narrow_strategies()) EXPECT_NO_THROW(OptionValues(s.options, {}, s.name)) << s.name;
  EXPECT_TRUE(names.count("sweep-axis"));
}

TEST(Options, ThePipelineRefusesAnOptionNeitherPhaseDeclares) {
  const Replay replay = test::record(test::random_scene(1, 8, 1));
  PipelineConfig config;
  config.broad = "sort-sweep";
  config.narrow = "obb-tree";
  config.options.values["sweep-axis"] = "1";
  EXPECT_NO_THROW(Pipeline(replay.geometry, config));
  config.broad = "brute-force";
  try {
    Pipeline(replay.geometry, config);
    ADD_FAILURE() << "brute-force took --sweep-axis";
  } catch (const UnsupportedError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--sweep-axis"), std::string::npos) << what;
    EXPECT_NE(what.find("brute-force"), std::string::npos) << what;
    EXPECT_NE(what.find("obb-tree"), std::string::npos) << what;
  }
}

TEST(Options, CaseNamesCarryWhatDiffersFromTheDefaultsAndParamsCarryEverything) {
  bench::BenchCase c;
  c.scene.objects = 64;
  c.scene.triangles = 8;
  c.config.broad = "sort-sweep";
  c.config.narrow = "obb-tree";
  const std::string plain = c.name("s");
  EXPECT_EQ(plain.find("sweep-axis"), std::string::npos) << plain;
  nlohmann::json params = c.params("s");
  EXPECT_EQ(params["sweep-axis"], "-1") << "a default is resolved into params";
  EXPECT_EQ(params["objects"], 64);
  EXPECT_EQ(params["broad"], "sort-sweep");
  EXPECT_EQ(params["motion"], "replay");
  c.config.options.values["sweep-axis"] = "2";
  EXPECT_EQ(c.name("s"), plain + "/sweep-axis:2");
  EXPECT_EQ(c.params("s")["sweep-axis"], "2");
  // The default given explicitly names the same case as the default left out.
  c.config.options.values["sweep-axis"] = "-1";
  EXPECT_EQ(c.name("s"), plain);
}

}  // namespace
}  // namespace collide
