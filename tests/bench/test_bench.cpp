// The suites: every one builds, names are unique and parse back to their parameters, and every
// combination left out says why.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "bench/bench.hpp"
#include "collide/error.hpp"
#include "collide/scene_description.hpp"
#include "generators/families.hpp"
#include "test_support.hpp"

namespace collide::bench {
namespace {

TEST(Suites, EveryCaseIsNamedOnceAndEverySkipHasAReason) {
  for (const std::string& name : suite_names()) {
    const Suite suite = make_suite(name);
    EXPECT_FALSE(suite.description.empty()) << name;
    EXPECT_FALSE(suite.cases.empty() && suite.skipped.empty()) << name << " neither runs nor skips anything";
    std::set<std::string> names;
    for (const BenchCase& c : suite.cases) {
      const std::string n = c.name(name);
      EXPECT_TRUE(names.insert(n).second) << "twice: " << n;
      if (c.extreme.empty()) {
        EXPECT_NE(n.find("/N:" + std::to_string(c.objects()) + "/"), std::string::npos) << n;
        EXPECT_NE(n.find("/T:" + std::to_string(c.triangles()) + "/"), std::string::npos) << n;
      } else {
        EXPECT_NE(n.find("/scene:" + c.extreme + "/N:2/"), std::string::npos) << n;
      }
      EXPECT_NE(n.find("/broad:" + c.config.broad + "/"), std::string::npos) << n;
    }
    for (const std::string& s : suite.skipped) EXPECT_NE(s.find(": "), std::string::npos) << "no reason: " << s;
  }
}

TEST(Suites, CudaPortSuiteCoversTheEarlierPortsTable) {
  const Suite port = make_suite("cuda-port");
  std::set<std::pair<std::size_t, std::size_t>> sizes;
  bool baseline = false;
  for (const BenchCase& c : port.cases) {
    sizes.insert({c.scene.objects, c.scene.triangles});
    baseline = baseline || (c.config.broad == "linked-list" && c.config.narrow == "obb-tree");
  }
  EXPECT_EQ(sizes.size(), 6u);
  for (std::size_t n : {1024u, 2048u, 4096u})
    for (std::size_t t : {8u, 24u}) EXPECT_TRUE(sizes.count({n, t})) << n << " x " << t;
  EXPECT_TRUE(baseline);
}

TEST(Suites, ScalingReachesMillionsOfObjectsAndTenThousandTriangles) {
  const Suite scaling = make_suite("scaling");
  std::size_t max_objects = 0, max_triangles = 0;
  auto note = [&](const std::string& line) {
    // Skipped entries name their sizes too: the suite covers them, a machine may not run them.
    const auto n = line.find("/N:"), t = line.find("/T:");
    if (n == std::string::npos || t == std::string::npos) return;  // a strategy this build lacks
    max_objects = std::max<std::size_t>(max_objects, std::stoul(line.substr(n + 3)));
    max_triangles = std::max<std::size_t>(max_triangles, std::stoul(line.substr(t + 3)));
  };
  for (const BenchCase& c : scaling.cases) note(c.name("scaling"));
  for (const std::string& s : scaling.skipped) note(s);
  EXPECT_GE(max_objects, 4u << 20);
  EXPECT_GE(max_triangles, 10000u);
}

// A name copied from a result file (Google Benchmark's, with its suffixes) picks the same case
// as the harness's own name; a filter that is no regex is one clear error.
TEST(Suites, FiltersTakeNamesAsResultsWriteThem) {
  Suite suite = make_suite("quick");
  ASSERT_GE(suite.cases.size(), 2u);
  suite.cases.resize(2);  // one with its iterations fixed, one left to Google Benchmark
  suite.cases[0].iterations = 3;
  suite.cases[1].iterations = 0;
  for (const BenchCase& c : suite.cases) {
    const std::string name = c.name(suite.name), reported = c.reported_name(suite.name);
    EXPECT_EQ(reported, name + (c.iterations == 3 ? "/iterations:3/manual_time" : "/manual_time"));
    for (const std::string& filter : {"^" + name + "$", "^" + reported + "$"}) {
      const std::vector<BenchCase> picked = select_cases(suite, filter);
      ASSERT_EQ(picked.size(), 1u) << filter;
      EXPECT_EQ(picked.front().name(suite.name), name);
    }
  }
  EXPECT_EQ(select_cases(suite, "").size(), suite.cases.size());
  EXPECT_TRUE(select_cases(suite, "^quick/nothing-of-this$").empty());
  EXPECT_THROW(select_cases(suite, "(unclosed"), UnsupportedError);
}

// --static off, a shared option away from its default, shows in the case's name and params; on,
// the default, leaves both as they were before the switch.
TEST(Suites, StaticOffShowsInTheNameAndParams) {
  const Suite suite = make_suite("quick");
  ASSERT_FALSE(suite.cases.empty());
  BenchCase c = suite.cases.front();
  EXPECT_EQ(c.name(suite.name).find("static"), std::string::npos);
  EXPECT_FALSE(c.params(suite.name).contains("static"));
  c.config.options.keep_unmoved = false;
  EXPECT_NE(c.name(suite.name).find("/static:off"), std::string::npos) << c.name(suite.name);
  EXPECT_EQ(c.params(suite.name).value("static", ""), "off");
}

// Where a GPU phase replays host poses, its params say whether they went up ahead (the default) and
// its name says where not (/upload-ahead:off); nowhere else: the CPU's phases and resident poses take
// no upload. A rigid form goes up ahead too, the replay held in it.
TEST(Suites, UploadAheadShowsWhereItApplies) {
  BenchCase c{BrownianOptions{}, PipelineConfig{"cell-sweep", "obb-tree", {}}};
  c.config.options.upload_ahead = false;
  EXPECT_EQ(c.name("narrow").find("upload-ahead"), std::string::npos) << "the CPU's phases upload nothing";
  EXPECT_FALSE(c.params("narrow").contains("upload-ahead"));
  if (!test::gpu_strategies_built()) GTEST_SKIP() << "the GPU strategies are not in this build";
  c.config.broad = "gpu-cell-sweep";
  c.config.narrow = "gpu-all-triangles";
  EXPECT_NE(c.name("narrow").find("/upload-ahead:off"), std::string::npos) << c.name("narrow");
  EXPECT_EQ(c.params("narrow").value("upload-ahead", ""), "off");
  c.config.options.upload_ahead = true;
  EXPECT_EQ(c.name("narrow").find("upload-ahead"), std::string::npos) << "the default is unnamed: " << c.name("narrow");
  EXPECT_EQ(c.params("narrow").value("upload-ahead", ""), "on");
  c.config.options.pose_upload = PoseUpload::Rigid;
  EXPECT_EQ(c.params("narrow").value("upload-ahead", ""), "on") << "a rigid form, the replay held in it";
  c.config.options.upload_ahead = false;
  EXPECT_NE(c.name("narrow").find("/upload-ahead:off"), std::string::npos) << c.name("narrow");
  c.config.options.upload_ahead = true;
  c.config.options.pose_upload = PoseUpload::Affine;
  c.config.broad = "cell-sweep";  // the GPU narrow phase uploads the poses itself
  EXPECT_EQ(c.params("narrow").value("upload-ahead", ""), "on");
  c.config.broad = "gpu-cell-sweep";
  c.device_motion = true;
  EXPECT_EQ(c.name("narrow").find("upload-ahead"), std::string::npos) << c.name("narrow");
  EXPECT_FALSE(c.params("narrow").contains("upload-ahead"));
}

// A case from poses resident on the device needs both phases chained there: a GPU broad phase and a
// narrow phase that takes queued candidates (gpu-bfs does not). Every suite's such cases have them,
// so that no run stops at a case the pipeline refuses.
TEST(Suites, ResidentCasesChainBothPhasesOnTheDevice) {
  if (!test::gpu_strategies_built()) GTEST_SKIP() << "the GPU strategies are not in this build";
  std::string why;
  if (!device_available(Device::Gpu, &why)) GTEST_SKIP() << "the suites list GPU cases only where a GPU runs: " << why;
  std::size_t resident = 0;
  for (const std::string& name : suite_names())
    for (const BenchCase& c : make_suite(name).cases) {
      if (!c.device_motion) continue;
      ++resident;
      EXPECT_EQ(find_broad(c.config.broad).device, Device::Gpu) << c.name(name);
      EXPECT_TRUE(!c.config.narrow.empty() && find_narrow(c.config.narrow).takes.queued) << c.name(name);
    }
  EXPECT_GT(resident, 0u);
}

// --pose-upload shows in the name and params of a case where a GPU phase is given host poses: after
// a GPU broad phase or a CPU one; not where both phases are the CPU's, nor from resident poses.
TEST(Suites, PoseUploadShowsWhereAGpuPhaseTakesHostPoses) {
  BenchCase c{BrownianOptions{}, PipelineConfig{"cell-sweep", "obb-tree", {}}};
  c.config.options.pose_upload = PoseUpload::RigidFloat;
  EXPECT_EQ(c.name("narrow").find("pose-upload"), std::string::npos) << "the CPU's phases upload nothing";
  EXPECT_FALSE(c.params("narrow").contains("pose-upload"));
  if (!test::gpu_strategies_built()) GTEST_SKIP() << "the GPU strategies are not in this build";
  c.config.narrow = "gpu-warp";
  EXPECT_NE(c.name("narrow").find("/pose-upload:rigid-float"), std::string::npos) << c.name("narrow");
  EXPECT_EQ(c.params("narrow").value("pose-upload", ""), "rigid-float");
  c.config.broad = "gpu-cell-sweep";
  c.config.options.pose_upload = PoseUpload::Rigid;
  EXPECT_NE(c.name("narrow").find("/pose-upload:rigid"), std::string::npos) << c.name("narrow");
  EXPECT_EQ(c.params("narrow").value("pose-upload", ""), "rigid");
  c.device_motion = true;
  EXPECT_EQ(c.name("narrow").find("pose-upload"), std::string::npos) << c.name("narrow");
  EXPECT_FALSE(c.params("narrow").contains("pose-upload"));
}

// The threads suite: the CPU pipeline on one thread (named /threads:1 once, though both phases
// declare it) and on every hardware thread (the default, unnamed), the peers without the option.
TEST(Suites, ThreadsSuiteNamesOneThreadOnceAndThePeersNone) {
  const Suite suite = make_suite("threads");
  std::size_t one = 0, all = 0;
  for (const BenchCase& c : suite.cases) {
    const std::string n = c.name(suite.name);
    const nlohmann::json p = c.params(suite.name);
    const std::size_t at = n.find("/threads:");
    if (at != std::string::npos) {
      EXPECT_EQ(n.find("/threads:", at + 1), std::string::npos) << "named twice: " << n;
      EXPECT_EQ(n.substr(at), "/threads:1") << n;
      EXPECT_EQ(p.value("threads", ""), "1") << n;
      ++one;
    } else if (p.contains("threads")) {
      EXPECT_EQ(p.value("threads", ""), "0") << n;
      ++all;
    } else {
      EXPECT_TRUE(find_broad(c.config.broad).peer) << n;
    }
  }
  EXPECT_EQ(one, all);
  EXPECT_GE(one, 6u) << "cell-sweep + obb-tree, cell-sweep and sort-sweep at 64K and 256K";
}

// The scenes suite's yardstick: the uniform scene of a family's candidate pairs an object, within
// 10% where a uniform scene can be that crowded (sparse mixed sizes, dense clusters), and nearer
// than the 5% scene where it cannot (a settled pile).
TEST(Suites, UniformLikeScenesMatchTheirFamilysCandidates) {
  const std::size_t n = 8192;
  MixedSizesOptions mixed;
  mixed.objects = n;
  mixed.frames = 2;
  ClustersOptions clusters;
  clusters.objects = n;
  clusters.frames = 2;
  BrownianOptions five_percent;
  five_percent.objects = n;
  five_percent.frames = 2;
  const double uniform = candidates_per_object(make_brownian(five_percent));
  for (const auto& [name, family] : std::vector<std::pair<std::string, SceneDescription>>{
           {"mixed-sizes", make_mixed_sizes(mixed)}, {"clusters", make_clusters(clusters)}}) {
    const double target = candidates_per_object(family);
    ASSERT_GT(std::abs(target - uniform), 0.3 * uniform) << name << ": the family should differ from the 5% scene";
    const SceneDescription like = uniform_like(family, n, 2);
    EXPECT_EQ(like.objects.size(), n);
    EXPECT_NEAR(candidates_per_object(like), target, 0.1 * target) << name;
  }
  PileOptions pile;
  pile.objects = 2000;
  pile.frames = 2;
  const SceneDescription settled = make_pile(pile);
  const double target = candidates_per_object(settled);
  const double nearest = candidates_per_object(uniform_like(settled, 2000, 2));
  five_percent.objects = 2000;
  EXPECT_LT(std::abs(nearest - target), std::abs(candidates_per_object(make_brownian(five_percent)) - target));
}

// The user's own scene: a strategy name or option that is no good fails before the file is read,
// naming it; each case takes the options its phases declare, and its name says those not default;
// a scene left with no case that runs is an error, not an empty suite.
TEST(Suites, UserSceneChecksItsRequestAndNamesItsOptions) {
  BenchOptions o;
  o.scene_file = "/nonexistent/scene.json";
  const auto fails_with = [&](const std::string& fragment) {
    try {
      make_user_scene_suite(o);
      ADD_FAILURE() << "no error, expected: " << fragment;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  o.broad = {"cell-sweep"};
  o.narrow = {"bogus"};
  fails_with("unknown narrow strategy 'bogus' (known: obb-tree");
  o.narrow = {"none"};
  o.strategy_options.values["sweep-axis"] = "3";
  fails_with("--sweep-axis is -1, 0, 1 or 2, not '3'");
  o.broad = {"linked-list"};
  o.strategy_options.values = {{"sweep-axis", "0"}};
  fails_with("--sweep-axis is an option of none of the strategies benchmarked (linked-list)");

  const auto dir = std::filesystem::temp_directory_path() / ("collide-user-scene-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  BrownianOptions b;
  b.objects = 64;
  b.frames = 3;
  write_scene_json((dir / "scene.json").string(), make_brownian(b));
  o.scene_file = (dir / "scene.json").string();
  o.broad = {"linked-list", "cell-sweep"};
  o.narrow = {"obb-tree", "none"};
  o.strategy_options = {};
  o.strategy_options.precision = Precision::Float;
  o.strategy_options.values = {{"threads", "1"}};
  const Suite suite = make_user_scene_suite(o);
  EXPECT_EQ(suite.name, "scene-" + dir.filename().string());
  std::set<std::string> names;
  for (const BenchCase& c : suite.cases) names.insert(c.name(suite.name));
  const std::string scene = suite.name + "/scene:" + dir.filename().string() + "/N:64/T:24/";
  EXPECT_EQ(names, (std::set<std::string>{scene + "broad:linked-list/narrow:obb-tree/precision:float/threads:1",
                                          scene + "broad:linked-list/narrow:none/precision:float",
                                          scene + "broad:cell-sweep/narrow:obb-tree/precision:float/threads:1",
                                          scene + "broad:cell-sweep/narrow:none/precision:float/threads:1"}));
  for (const BenchCase& c : suite.cases) EXPECT_TRUE(c.count_errors) << c.name(suite.name);
  o.narrow = {"obb-tree"};  // the world frame is every triangle pair's alone: nothing left to run
  o.strategy_options.frame = Frame::World;
  fails_with("no case of " + suite.name + " can run here: " + scene +
             "broad:linked-list/narrow:obb-tree/precision:float/frame:world/threads:1: obb-tree computes in the "
             "first object's frame only");
  std::filesystem::remove_all(dir);
}

// A modelled case's errors are counted against the oracle on the meshes as they are: on a scene of
// 24-triangle sphere meshes, --model tolerance=0.3 takes each as its bounding sphere, whose extra
// contacts the spheres' row reports, while obb-tree's row (which decides the meshes) reports none;
// both names and params carry the model, and the suite says what it replaced.
TEST(Suites, ModelledCasesCountTheirErrorsAgainstTheMeshes) {
  const auto dir = std::filesystem::temp_directory_path() / ("collide-model-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  BrownianOptions b;
  b.objects = 256;
  b.frames = 3;
  write_scene_json((dir / "scene.json").string(), make_brownian(b));
  BenchOptions o;
  o.scene_file = (dir / "scene.json").string();
  o.broad = {"cell-sweep"};
  o.narrow = {"spheres", "obb-tree"};
  o.model = parse_model("tolerance=0.3");
  o.out_dir = (dir / "results").string();
  o.min_time = 0.01;
  const Suite suite = make_user_scene_suite(o);
  ASSERT_EQ(suite.modelled.size(), 1u);
  EXPECT_NE(suite.modelled[0].find("as the sphere of radius"), std::string::npos) << suite.modelled[0];
  ASSERT_EQ(suite.cases.size(), 2u);
  for (const BenchCase& c : suite.cases) {
    EXPECT_NE(c.name(suite.name).find("/precision:double/model:tolerance=0.3"), std::string::npos)
        << c.name(suite.name);
    EXPECT_EQ(c.params(suite.name).value("model", ""), "tolerance=0.3");
    EXPECT_TRUE(c.count_errors);
  }
  std::ifstream in(run_bench(o));
  const nlohmann::json doc = nlohmann::json::parse(in);
  std::map<std::string, nlohmann::json> rows;
  for (const nlohmann::json& row : doc["benchmarks"]) rows[row["params"]["narrow"]] = row;
  ASSERT_EQ(rows.size(), 2u);
  const nlohmann::json &spheres = rows["spheres"], &meshes = rows["obb-tree"];
  EXPECT_EQ(meshes["false_negatives"].get<double>() + meshes["false_positives"].get<double>(), 0);
  EXPECT_GT(spheres["false_negatives"].get<double>() + spheres["false_positives"].get<double>(), 0);
  // The same oracle for both, the meshes' answer: obb-tree's pairs.
  EXPECT_EQ(spheres["oracle_pairs"], meshes["colliding_pairs_all_frames"]);
  EXPECT_EQ(spheres["oracle_pairs"], meshes["oracle_pairs"]);
  std::filesystem::remove_all(dir);
}

// The model suite's modelled rows name their model, beside rows of the same scene without one.
TEST(Suites, ModelSuiteNamesItsModels) {
  const Suite suite = make_suite("model");
  std::set<std::string> models;
  bool unmodelled_meshes = false;
  for (const BenchCase& c : suite.cases) {
    const std::string n = c.name(suite.name);
    if (c.model.enabled) {
      models.insert(to_string(c.model));
      EXPECT_NE(n.find("/model:" + to_string(c.model)), std::string::npos) << n;
      EXPECT_TRUE(c.count_errors || c.device_motion) << n;
    } else {
      EXPECT_EQ(n.find("/model:"), std::string::npos) << n;
      unmodelled_meshes = unmodelled_meshes || n.find("scene:brownian-sphere-meshes/") != std::string::npos;
    }
  }
  EXPECT_EQ(models, (std::set<std::string>{"auto", "tolerance=0.05", "tolerance=0.3"}));
  EXPECT_TRUE(unmodelled_meshes);
}

TEST(Suites, UnknownSuiteFailsClearly) {
  try {
    make_suite("fastest");
    ADD_FAILURE();
  } catch (const UnsupportedError& e) {
    EXPECT_NE(std::string(e.what()).find("cuda-port"), std::string::npos);
  }
}

}  // namespace
}  // namespace collide::bench
