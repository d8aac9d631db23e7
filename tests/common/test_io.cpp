// File formats: round trips, and one clear error per class of bad input, naming the file and
// the line, object or frame.
#include <gtest/gtest.h>

#include <cstdlib>

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/pose.hpp"
#include "collide/scene_description.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"

namespace collide {
namespace {

namespace fs = std::filesystem;

class Files : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("collide-io-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  // A large file written a piece at a time, so that this process keeps no large heap that a
  // memory cap below would not count.
  std::string write_repeated(const std::string& name, const std::string& head, const std::string& piece,
                             std::size_t times, const std::string& tail) {
    const std::string path = (dir_ / name).string();
    std::ofstream out(path);
    out << head;
    for (std::size_t k = 0; k < times; ++k) out << piece;
    out << tail;
    return path;
  }

  // Runs `load` and requires an InputError whose one-line message contains every fragment.
  template <class F>
  void expect_error(F load, std::initializer_list<std::string> fragments) {
    try {
      load();
      ADD_FAILURE() << "no error for bad input";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find('\n'), std::string::npos) << "more than one line: " << message;
      for (const std::string& f : fragments)
        EXPECT_NE(message.find(f), std::string::npos) << "'" << f << "' not in: " << message;
    }
  }

  fs::path dir_;
};

// Runs `read` in a death test's child with its address space capped at what is in use plus
// `headroom`: exit 3 on a ResourceError (its message on stderr), 4 on any other exception.
template <class F>
[[noreturn]] void read_under_memory_cap(F read, rlim_t headroom) {
  ::malloc_trim(0);  // what the heap holds free is not counted as in use
  long pages = 0;
  std::ifstream("/proc/self/statm") >> pages;
  const rlim_t limit = rlim_t(pages) * rlim_t(::sysconf(_SC_PAGESIZE)) + headroom;
  const rlimit cap{limit, limit};
  ::setrlimit(RLIMIT_AS, &cap);
  try {
    read();
  } catch (const ResourceError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    std::_Exit(3);
  } catch (...) {
    std::_Exit(4);
  }
  std::_Exit(0);
}

const std::string kTriangle = "1\n0 0 0  1 0 0  0 1 0\n";
const std::string kIdentity = "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";

TEST_F(Files, VCollideMeshesInAnyLayout) {
  const std::string one_line = write("a.inp", "2 0 0 0 1 0 0 0 1 0 0 0 1 1 0 1 0 1 1");
  const std::string spread = write("b.inp", "+2\n\n0\n0 0\n1e0 0 0 0 +1 0\n\n\n0 0 1.\t1 0 1\r\n.0 1 1\n");
  const auto a = read_vcollide_meshes(one_line), b = read_vcollide_meshes(spread);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(a[0].size(), 2u);
  for (int t = 0; t < 2; ++t)
    for (int v = 0; v < 3; ++v) EXPECT_TRUE(a[0][t].v[v] == b[0][t].v[v]);
}

TEST_F(Files, VCollideRoundTrip) {
  const std::vector<Mesh> blocks = {make_uv_sphere(24, 1.0), make_cube(0.5)};
  write_vcollide_meshes((dir_ / "m.inp").string(), blocks);
  const auto back = read_vcollide_meshes((dir_ / "m.inp").string());
  ASSERT_EQ(back.size(), 2u);
  for (int m = 0; m < 2; ++m) {
    ASSERT_EQ(back[m].size(), blocks[m].size());
    for (std::size_t t = 0; t < blocks[m].size(); ++t)
      for (int v = 0; v < 3; ++v) EXPECT_TRUE(back[m][t].v[v] == blocks[m][t].v[v]);  // exact: 17 digits
  }
  std::vector<Pose> poses;
  for (int k = 0; k < 6; ++k) {
    const double c = std::cos(0.3 * k), s = std::sin(0.3 * k);
    poses.push_back(make_similarity_pose({{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}}, 1.0 + 0.1 * k, {0.1 * k, 1e6, -3.0}));
  }
  write_vcollide_poses((dir_ / "t").string(), poses, 2);
  const Replay replay = load_vcollide((dir_ / "m.inp").string(), (dir_ / "t").string(), 2);
  ASSERT_EQ(replay.frame_count(), 3u);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    EXPECT_TRUE(replay.poses[k].similarity);
    EXPECT_NEAR(replay.poses[k].scale, poses[k].scale, 1e-15);
    for (int r = 0; r < 3; ++r) EXPECT_TRUE(replay.poses[k].affine.linear.row[r] == poses[k].affine.linear.row[r]);
    EXPECT_TRUE(replay.poses[k].affine.translation == poses[k].affine.translation);
  }
  EXPECT_EQ(replay.geometry.object_mesh, (std::vector<uint32_t>{0, 1}));
}

TEST_F(Files, OneMeshBlockIsInstancedForEveryObject) {
  const std::string mesh = write("m.inp", kTriangle);
  std::string trans;
  for (int k = 0; k < 6; ++k) trans += kIdentity;
  const Replay replay = load_vcollide(mesh, write("t", trans), 3);
  EXPECT_EQ(replay.geometry.meshes.size(), 1u);
  EXPECT_EQ(replay.geometry.object_mesh, (std::vector<uint32_t>{0, 0, 0}));
  EXPECT_EQ(replay.frame_count(), 2u);
}

TEST_F(Files, BadMeshFiles) {
  expect_error([&] { read_vcollide_meshes((dir_ / "missing.inp").string()); }, {"missing.inp", "cannot open"});
  expect_error([&] { read_vcollide_meshes(write("empty.inp", "  \n")); }, {"empty.inp", "no mesh block"});
  expect_error([&] { read_vcollide_meshes(write("word.inp", "1\n0 0 0\n1 zero 0\n0 1 0\n")); },
               {"word.inp:3", "'zero'"});
  expect_error([&] { read_vcollide_meshes(write("nan.inp", "1\n0 0 0 1 0 0 0 nan 0\n")); },
               {"nan.inp:2", "not a finite number"});
  expect_error([&] { read_vcollide_meshes(write("inf.inp", "1\n0 0 0 1 0 0 0 1 inf\n")); },
               {"inf.inp:2", "not a finite number"});
  expect_error([&] { read_vcollide_meshes(write("huge.inp", "1\n0 0 0 1 0 0 0 1 1e999\n")); },
               {"huge.inp:2", "out of range"});
  expect_error([&] { read_vcollide_meshes(write("zero.inp", "0\n")); }, {"zero.inp:1", "triangle count 0"});
  expect_error([&] { read_vcollide_meshes(write("neg.inp", "-3\n")); }, {"neg.inp:1", "triangle count -3"});
  expect_error([&] { read_vcollide_meshes(write("frac.inp", "2.5\n")); }, {"frac.inp:1", "integer", "'2.5'"});
  expect_error(
      [&] { read_vcollide_meshes(write("short.inp", "2\n0.0 0.0 0.0 1.0 0.0 0.0 0.0 1.0 0.0\n0.0 0.0 1.0\n")); },
      {"short.inp:3", "ends early"});
  expect_error([&] { read_vcollide_meshes(write("second.inp", kTriangle + "x\n")); },
               {"second.inp:3", "triangle count", "'x'"});
}

// Input that would take unbounded memory or time fails at once, and an error echoes at most a few
// dozen characters of the text it quotes.
TEST_F(Files, MeshFilesAreBoundedBeforeTheyAreRead) {
  // 1e8 triangles declared in a few bytes: refused before 7 GB are allocated for them.
  expect_error([&] { read_vcollide_meshes(write("declared.inp", "100000000\n" + kTriangle.substr(2))); },
               {"declared.inp:1", "declares 100000000 triangles", "hold at most 1"});
  expect_error([&] { read_vcollide_meshes(write("second.inp", kTriangle + "2000000000\n0 0 0\n")); },
               {"second.inp:3", "mesh block 1 declares 2000000000 triangles"});
  // A device that never ends, and binary data: the first bytes that are no text stop the read.
  expect_error([&] { read_vcollide_meshes("/dev/zero"); }, {"/dev/zero:1", "byte 0x00 is not text"});
  expect_error([&] { read_vcollide_meshes(write("bin.inp", "1\n0 0 0 1 0\x01 0 0 1 0\n")); },
               {"bin.inp:2", "byte 0x01"});
  expect_error([&] { read_vcollide_meshes(write("long.inp", "1\n" + std::string(5000, '7') + "\n")); },
               {"long.inp:2", "longer than 1024 characters"});
  try {
    read_vcollide_meshes(write("echo.inp", "1\n0 0 0 1 0 0 0 1 " + std::string(1000, 'x') + "\n"));
    ADD_FAILURE() << "no error for a word among the numbers";
  } catch (const InputError& e) {
    EXPECT_LT(std::strlen(e.what()), 300u) << e.what();
    EXPECT_NE(std::string(e.what()).find("xxx..."), std::string::npos) << e.what();
  }
}

// A text transform file holds no object count: a count that divides its poses but makes every
// object jump between frames is refused, the error naming the count its motion shows, unless the
// frame count is stated too.
TEST_F(Files, TransformFilesReadAsTheirMotionShows) {
  std::string text;
  for (int f = 0; f < 8; ++f)
    for (int i = 0; i < 3; ++i)
      text += "1 0 0 " + std::to_string(10 * i + 0.1 * f) + " 0 1 0 0 0 0 1 " + std::to_string(5 * i) + " 0 0 0 1\n";
  const std::string path = write("moving", text);
  EXPECT_EQ(read_vcollide_poses(path, 3).size(), 24u);
  expect_error([&] { read_vcollide_poses(path, 6); },
               {"moving", "24 poses move continuously as 8 frames of 3 objects, not as 4 frames of 6", "--frames 4"});
  expect_error([&] { read_vcollide_poses(path, 12); }, {"moving", "not as 2 frames of 12"});
  expect_error([&] { read_vcollide_poses(path, 24); }, {"moving", "not as 1 frame of 24"});
  EXPECT_EQ(read_vcollide_poses(path, 6, 4).size(), 24u);  // as stated
  expect_error([&] { read_vcollide_poses(path, 6, 5); }, {"moving", "24 poses is 4 frames of 6 objects, not 5"});
  // One frame of objects placed in a row is no object moving along it.
  std::string row;
  for (int i = 0; i < 100; ++i) row += "1 0 0 " + std::to_string(i) + " 0 1 0 0 0 0 1 0 0 0 0 1\n";
  EXPECT_EQ(read_vcollide_poses(write("row", row), 100).size(), 100u);
  // Still objects show no layout: any count that divides the poses is taken.
  std::string still;
  for (int k = 0; k < 12; ++k) still += kIdentity;
  EXPECT_EQ(read_vcollide_poses(write("still", still), 4).size(), 12u);
  // A count the file cannot hold fails before a pose is allocated.
  const std::string mesh = write("m.inp", kTriangle);
  expect_error([&] { load_vcollide(mesh, path, 1000000000); },
               {"moving", "a frame of 1000000000 objects", "hold at most"});
  expect_error([&] { load_vcollide(mesh, path, 3, 1000000); }, {"moving", "1000000 frames of 3 objects"});
}

TEST_F(Files, BadTransformFiles) {
  const std::string mesh = write("m.inp", kTriangle);
  expect_error([&] { load_vcollide(mesh, (dir_ / "none").string(), 1); }, {"none", "cannot open"});
  expect_error([&] { load_vcollide(mesh, write("empty", ""), 1); }, {"empty", "no frames"});
  // 3 matrices for 2 objects: one frame and a half.
  expect_error([&] { load_vcollide(mesh, write("half", kIdentity + kIdentity + kIdentity), 2); },
               {"half", "48 numbers", "not a whole number of frames", "2 objects"});
  expect_error([&] { load_vcollide(mesh, write("cut", kIdentity + "1 0 0\n"), 1); },
               {"cut", "frame 1 object 0", "cut short"});
  expect_error([&] { load_vcollide(mesh, write("word", kIdentity + "1 0 0 0\n0 1 0 0\n0 0 one 0\n0 0 0 1\n"), 1); },
               {"word:7", "'one'"});
  expect_error([&] { load_vcollide(mesh, write("nan", "1 0 0 0 0 1 0 0 0 0 1 NaN 0 0 0 1\n"), 1); },
               {"nan:1", "not a finite number"});
  expect_error([&] { load_vcollide(mesh, write("proj", kIdentity + "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0.5 1\n"), 1); },
               {"proj:5", "frame 1 object 0", "last row"});
  // Nearly 0 0 0 1 is said as it is, not rounded to what was expected.
  expect_error([&] { load_vcollide(mesh, write("near", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1e-300 1.0000001\n"), 1); },
               {"near:1", "last row is 0 0 1e-300 1.0000001, expected 0 0 0 1"});
  expect_error([&] { load_vcollide(mesh, write("flat", "1 0 0 0\n0 1 0 0\n0 0 0 0\n0 0 0 1\n"), 1); },
               {"flat:1", "frame 0 object 0", "singular"});
  // Two mesh blocks for three objects.
  expect_error(
      [&] {
        load_vcollide(write("two.inp", kTriangle + kTriangle), write("t3", kIdentity + kIdentity + kIdentity), 3);
      },
      {"two.inp", "2 mesh blocks for 3 objects"});
  expect_error([&] { load_vcollide(mesh, write("t0", kIdentity), 0); }, {"object count must be positive"});
}

// The binary pose file: the same doubles back, its object count from the header, and one clear
// error where the header and the file disagree, before anything is allocated.
TEST_F(Files, BinaryPoseFilesRoundTripAndCheckTheirHeader) {
  const std::string mesh = write("m.inp", kTriangle);
  std::vector<Pose> poses;
  for (int k = 0; k < 6; ++k) {
    const double c = std::cos(0.7 * k), s = std::sin(0.7 * k);
    poses.push_back(make_similarity_pose({{{c, 0, s}, {0, 1, 0}, {-s, 0, c}}}, 0.5 + k, {1e7 + 0.1 * k, -2.0, 1e-9}));
  }
  const std::string path = (dir_ / "run.poses").string();
  write_vcollide_poses(path, poses, 3);
  EXPECT_TRUE(is_binary_pose_file(path));
  EXPECT_EQ(fs::file_size(path), 32u + 6u * 96u);
  std::size_t objects = 0;
  EXPECT_EQ(read_binary_poses_header(path, objects), 2u);
  EXPECT_EQ(objects, 3u);
  const Replay replay = load_vcollide(mesh, path, 3);
  ASSERT_EQ(replay.poses.size(), poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    for (int r = 0; r < 3; ++r) EXPECT_TRUE(replay.poses[k].affine.linear.row[r] == poses[k].affine.linear.row[r]);
    EXPECT_TRUE(replay.poses[k].affine.translation == poses[k].affine.translation);
  }
  expect_error([&] { load_vcollide(mesh, path, 2); }, {"run.poses", "header says 3 objects, not 2"});
  // A header declaring more frames than the file holds, and a file cut short.
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::string huge = bytes;
  const uint64_t frames = uint64_t(1) << 60;
  std::memcpy(huge.data() + 16, &frames, 8);
  expect_error([&] { load_vcollide(mesh, write("huge.poses", huge), 3); }, {"huge.poses", "hold 2"});
  expect_error([&] { load_vcollide(mesh, write("cut.poses", bytes.substr(0, bytes.size() - 8)), 3); },
               {"cut.poses", "hold 1"});
  std::string longer = bytes + std::string(8, '\0');
  expect_error([&] { load_vcollide(mesh, write("long.poses", longer), 3); }, {"long.poses", "but the file has 616"});
  std::string singular = bytes;
  const double zero = 0;
  for (int k = 0; k < 12; ++k) std::memcpy(singular.data() + 32 + 96 * 4 + 8 * k, &zero, 8);
  expect_error([&] { load_vcollide(mesh, write("flat.poses", singular), 3); }, {"flat.poses", "frame 1 object 1"});
  std::string nan = bytes;
  const double not_a_number = std::nan("");
  std::memcpy(nan.data() + 32 + 96 * 5 + 8 * 3, &not_a_number, 8);
  expect_error([&] { load_vcollide(mesh, write("nan.poses", nan), 3); },
               {"nan.poses", "frame 1 object 2", "NaN or Inf"});
}

TEST_F(Files, ShearIsReadAsAGeneralAffinePose) {
  const std::string mesh = write("m.inp", kTriangle);
  const Replay replay =
      load_vcollide(mesh, write("shear", "1 0.5 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1\n"), 1);
  EXPECT_FALSE(replay.poses[0].similarity);
  EXPECT_TRUE(replay.poses[1].similarity);
  EXPECT_DOUBLE_EQ(replay.poses[1].scale, 2.0);
  EXPECT_GT(replay.poses[0].stretch, 1.2);  // largest singular value of [[1, .5], [0, 1]] is 1.28
}

TEST_F(Files, ObjRoundTripAndErrors) {
  const Mesh torus = make_torus(100, 1.0, 0.3);
  write_obj((dir_ / "t.obj").string(), torus);
  const Mesh back = read_obj((dir_ / "t.obj").string());
  ASSERT_EQ(back.size(), torus.size());
  for (std::size_t t = 0; t < torus.size(); ++t)
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(back[t].v[v][k], torus[t].v[v][k]);
  // A quad is triangulated.
  EXPECT_EQ(read_obj(write("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")).size(), 2u);
  expect_error([&] { read_obj((dir_ / "no.obj").string()); }, {"no.obj", "cannot open"});
  expect_error([&] { read_obj(write("points.obj", "v 0 0 0\nv 1 0 0\n")); }, {"points.obj", "no faces"});
  expect_error([&] { read_obj(write("bad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n")); }, {"bad.obj"});
}

// Each bad OBJ line is named: indices out of range (one that would overflow 3 * index among
// them), coordinates that are no finite numbers, binary data and runaway lines.
TEST_F(Files, BadObjFilesNameTheLine) {
  const std::string square = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
  expect_error([&] { read_obj(write("far.obj", square + "f 1 2 1431655767\n")); },
               {"far.obj:5", "vertex 1431655767", "has 4"});
  expect_error([&] { read_obj(write("later.obj", square + "f 1 2 5\nf 1 2 3\n")); }, {"later.obj:5", "vertex 5"});
  expect_error([&] { read_obj(write("back.obj", square + "f -1 -2 -5\n")); }, {"back.obj:5", "vertex -5"});
  expect_error([&] { read_obj(write("zero.obj", square + "f 0 1 2\n")); }, {"zero.obj:5", "vertex index", "'0'"});
  expect_error([&] { read_obj(write("word.obj", square + "f 1 two 3\n")); }, {"word.obj:5", "'two'"});
  expect_error([&] { read_obj(write("nan.obj", "v 0 0 0\nv 1 nan 0\nv 1 1 0\nf 1 2 3\n")); },
               {"nan.obj:2", "'nan'", "not a finite number"});
  expect_error([&] { read_obj(write("abc.obj", "v 0 0 0\nv 1 0 0\nv abc 1 0\nf 1 2 3\n")); }, {"abc.obj:3", "'abc'"});
  expect_error([&] { read_obj(write("huge.obj", "v 0 0 1e999\nv 1 0 0\nv 1 1 0\nf 1 2 3\n")); },
               {"huge.obj:1", "out of range"});
  expect_error([&] { read_obj(write("two.obj", "v 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n")); },
               {"two.obj:1", "3 coordinates"});
  expect_error([&] { read_obj("/dev/zero"); }, {"/dev/zero:1", "not text"});
  expect_error([&] { read_obj(write("line.obj", "# " + std::string(5 << 20, 'x') + "\n")); },
               {"line.obj:1", "a line longer than"});
  // Comments, texture and normal indices, and the extra w or colour are no vertices' business.
  EXPECT_EQ(read_obj(write("fine.obj", square + "v 0 0 1 1\n# a face\nvt 0 0\nvn 0 0 1\nf 1/1/1 2//1 -3\n")).size(),
            1u);
}

TEST_F(Files, SceneJsonRoundTrip) {
  BrownianOptions options;
  options.objects = 20;
  options.speed = Speed::Fast;
  options.density = 0.1;
  options.seed = 5;
  options.frames = 7;
  options.response = ResponseModel::Elastic;
  SceneDescription scene = make_brownian(options);
  scene.mesh_specs.push_back({{"file", "box.obj"}});
  write_obj((dir_ / "box.obj").string(), make_cube(1.0));
  scene.meshes.push_back(make_cube(1.0));
  scene.objects[3].mesh = 1;
  scene.objects[3].scale = 2.5;
  scene.objects[4].velocity = {1, 2, 3};
  scene.objects[5].fixed = true;
  scene.gravity = {0, -0.5, 0.125};
  write_scene_json((dir_ / "scene.json").string(), scene);
  const SceneDescription back = read_scene_json((dir_ / "scene.json").string(), mesh_from_spec);
  EXPECT_EQ(back.frames, 7u);
  EXPECT_EQ(back.seed, 5u);
  EXPECT_EQ(back.motion, MotionModel::Brownian);
  EXPECT_EQ(back.brownian_sigma, scene.brownian_sigma);
  EXPECT_EQ(back.response, ResponseModel::Elastic);
  EXPECT_TRUE(back.gravity == scene.gravity);
  ASSERT_TRUE(back.walls.has_value());
  EXPECT_TRUE(back.walls->hi == scene.walls->hi);
  ASSERT_EQ(back.meshes.size(), 2u);
  EXPECT_EQ(back.meshes[0].size(), scene.meshes[0].size());
  EXPECT_EQ(back.meshes[1].size(), 12u);  // read from box.obj beside the scene file
  ASSERT_EQ(back.objects.size(), scene.objects.size());
  for (std::size_t i = 0; i < back.objects.size(); ++i) {
    EXPECT_EQ(back.objects[i].mesh, scene.objects[i].mesh);
    EXPECT_TRUE(back.objects[i].position == scene.objects[i].position);
    EXPECT_TRUE(back.objects[i].velocity == scene.objects[i].velocity);
    EXPECT_TRUE(back.objects[i].angular_velocity == scene.objects[i].angular_velocity);
    EXPECT_EQ(back.objects[i].scale, scene.objects[i].scale);
    EXPECT_EQ(back.objects[i].fixed, i == 5);
    for (int r = 0; r < 3; ++r) EXPECT_TRUE(back.objects[i].rotation.row[r] == scene.objects[i].rotation.row[r]);
  }
}

TEST_F(Files, BadSceneJson) {
  auto load = [&](const std::string& name, const std::string& text) {
    return [this, name, text] { read_scene_json(write(name, text), mesh_from_spec); };
  };
  const std::string mesh = R"("meshes": [{"generator": "sphere", "triangles": 24}])";
  expect_error(load("syntax.json", "{\"frames\": 3,"), {"syntax.json", "not valid JSON"});
  expect_error(load("nomesh.json", R"({"objects": [{}]})"), {"nomesh.json", "meshes"});
  expect_error(load("noobj.json", "{" + mesh + "}"), {"noobj.json", "objects"});
  expect_error(load("range.json", "{" + mesh + R"(, "objects": [{}, {"mesh": 4}]})"),
               {"range.json", "objects[1].mesh", "out of range"});
  expect_error(load("vec.json", "{" + mesh + R"(, "objects": [{"position": [1, 2]}]})"),
               {"vec.json", "objects[0].position", "3 numbers"});
  expect_error(load("rot.json", "{" + mesh + R"(, "objects": [{"rotation": [[1,0,0],[0,2,0],[0,0,1]]}]})"),
               {"rot.json", "objects[0].rotation", "not a rotation"});
  expect_error(load("scale.json", "{" + mesh + R"(, "objects": [{"scale": -1}]})"), {"scale.json", "objects[0].scale"});
  expect_error(load("gen.json", R"({"meshes": [{"generator": "teapot"}], "objects": [{}]})"),
               {"gen.json", "meshes[0].generator", "teapot"});
  expect_error(load("tri.json", R"({"meshes": [{"generator": "sphere", "triangles": 0}], "objects": [{}]})"),
               {"tri.json", "meshes[0].triangles"});
  expect_error(load("file.json", R"({"meshes": [{"file": "nowhere.obj"}], "objects": [{}]})"),
               {"nowhere.obj", "cannot open"});
  expect_error(load("motion.json", "{" + mesh + R"(, "objects": [{}], "motion": {"model": "brownian"}})"),
               {"motion.json", "sigma"});
  expect_error(load("frames.json", "{" + mesh + R"(, "objects": [{}], "frames": 0})"), {"frames.json", "frames"});
  expect_error(load("resp.json", "{" + mesh + R"(, "objects": [{}], "response": "sticky"})"), {"resp.json", "sticky"});
  expect_error(load("fixed.json", "{" + mesh + R"(, "objects": [{}, {"fixed": 1}]})"),
               {"fixed.json", "objects[1].fixed", "true or false"});
  expect_error(load("gravity.json", "{" + mesh + R"(, "objects": [{}], "gravity": [0, -1]})"),
               {"gravity.json", "gravity", "3 numbers"});
  expect_error(load("terrain.json", R"({"meshes": [{"generator": "terrain", "size": [10]}], "objects": [{}]})"),
               {"terrain.json", "meshes[0].size"});
  expect_error(load("bumps.json", R"({"meshes": [{"generator": "terrain", "bumps": -2}], "objects": [{}]})"),
               {"bumps.json", "meshes[0].bumps"});
  // A misspelt key is refused, never read as its default: at the top, in an object, in a mesh spec.
  expect_error(load("key.json", "{" + mesh + R"(, "objects": [{}], "frame": 2})"),
               {"key.json", "unknown key 'frame'", "frames"});
  expect_error(load("okey.json", "{" + mesh + R"(, "objects": [{"positon": [1, 2, 3]}]})"),
               {"okey.json", "objects[0]: unknown key 'positon'", "position"});
  expect_error(load("static.json", "{" + mesh + R"(, "objects": [{"static": true}]})"),
               {"static.json", "objects[0]: unknown key 'static'", "fixed"});
  expect_error(load("mkey.json", R"({"meshes": [{"generator": "sphere", "triangels": 80}], "objects": [{}]})"),
               {"mkey.json", "meshes[0]: unknown key 'triangels'", "triangles"});
  expect_error(load("fkey.json", R"({"meshes": [{"file": "a.obj", "scale": 2}], "objects": [{}]})"),
               {"fkey.json", "meshes[0]: unknown key 'scale'"});
  expect_error(load("sigma.json", "{" + mesh + R"(, "objects": [{}], "motion": {"model": "brownian", "sigmaa": 1}})"),
               {"sigma.json", "motion: unknown key 'sigmaa'"});
  expect_error(
      load("walls.json", "{" + mesh + R"(, "objects": [{}], "walls": {"min": [0,0,0], "max": [1,1,1], "lo": 0}})"),
      {"walls.json", "walls: unknown key 'lo'"});
  expect_error(load("two.json", "{" + mesh + R"(, "objects": [{"quaternion": [1,0,0,0], "axis_angle": [0,0,1,1]}]})"),
               {"two.json", "objects[0]", "not several"});
  expect_error(load("format.json", "{" + mesh + R"(, "objects": [{}], "format": "other"})"), {"format.json", "format"});
  expect_error(load("version.json", "{" + mesh + R"(, "objects": [{}], "version": 2})"),
               {"version.json", "version 1, got 2"});
}

// What nlohmann's parser lets pass or reports without the file: duplicate keys (the last would
// win), numbers beyond a double, nesting without bound; and values that overflow once read.
TEST_F(Files, SceneJsonRefusesWhatItCannotReadFaithfully) {
  auto load = [&](const std::string& name, const std::string& text) {
    return [this, name, text] { read_scene_json(write(name, text), mesh_from_spec); };
  };
  const std::string mesh = R"("meshes": [{"generator": "sphere", "triangles": 24}])";
  expect_error(load("dup.json", "{" + mesh + R"(, "objects": [{}], "frames": 2, "frames": 3})"),
               {"dup.json", "key 'frames' appears twice"});
  expect_error(load("dup2.json", "{" + mesh + R"(, "objects": [{}, {"position": [0, 0, 0], "position": [1, 1, 1]}]})"),
               {"dup2.json", "objects[1]: key 'position' appears twice"});
  expect_error(load("big.json", "{" + mesh + ",\n\"objects\": [{\"position\": [0, 1e400, 0]}]}"),
               {"big.json:2", "objects[0].position[1]", "'1e400' is out of range"});
  expect_error(load("syntax.json", "{\"frames\": 3,\n\n \"dt\": }"), {"syntax.json:3", "not valid JSON"});
  expect_error(load("deep.json", std::string(100, '[') + std::string(100, ']')), {"deep.json", "nested deeper than"});
  expect_error(load("zero.json", std::string(10, '\0')), {"zero.json:1", "not text"});
  // Four 1e300s are a direction, but their norm is no double: normalized they would be the identity.
  expect_error(load("quat.json", "{" + mesh + R"(, "objects": [{"quaternion": [1e300, 1e300, 1e300, 1e300]}]})"),
               {"quat.json", "objects[0].quaternion", "overflows"});
  expect_error(load("axis.json", "{" + mesh + R"(, "objects": [{"axis_angle": [1e300, 1e300, 0, 1]}]})"),
               {"axis.json", "objects[0].axis_angle", "overflows"});
  expect_error(load("frames.json", "{" + mesh + R"(, "objects": [{}], "frames": 1000000000000000000})"),
               {"frames.json", "frames: 1000000000000000000 is more than"});
  // A huge value is quoted in a few dozen characters.
  for (const std::string& spec : {R"({"generator": ")" + std::string(100000, 'g') + R"("})",
                                  R"({"generator": "terrain", "bumps": ")" + std::string(100000, 'b') + R"("})"}) {
    try {
      load("gen.json", R"({"meshes": [)" + spec + R"(], "objects": [{}]})")();
      ADD_FAILURE() << "no error for " << spec.substr(0, 40);
    } catch (const InputError& e) {
      EXPECT_LT(std::strlen(e.what()), 300u) << e.what();
    }
  }
  std::string numbers;
  for (int k = 0; k < 100000; ++k) numbers += std::to_string(k) + ",";
  try {
    load("long.json", "{" + mesh + R"(, "objects": [{"position": [)" + numbers + "0]}]}")();
    ADD_FAILURE() << "no error for a long position";
  } catch (const InputError& e) {
    EXPECT_LT(std::strlen(e.what()), 300u) << e.what();
    EXPECT_NE(std::string(e.what()).find("objects[0].position: expected an array of 3 numbers, got [0, 1, 2"),
              std::string::npos)
        << e.what();
  }
}

// Memory running out while a scene is parsed is an error naming the file and the stage, not an
// abort from a destructor that allocates while the exception unwinds.
// ASan and UBSan reserve terabytes of address space: a sanitized build (scripts/sanitize) cannot
// run under a memory cap, and its allocator reports the failure itself.
#define SKIP_UNDER_SANITIZERS()                                                                          \
  do {                                                                                                   \
    if (const char* sanitized = std::getenv("COLLIDE_SANITIZED"))                                        \
      GTEST_SKIP() << "a sanitized build (" << sanitized << ") cannot run under an address space limit"; \
  } while (0)

TEST_F(Files, SceneJsonOutOfMemoryIsAnError) {
  SKIP_UNDER_SANITIZERS();
  // 16M values: some 512 MB as a document.
  const std::string path = write_repeated(
      "huge.json", R"({"meshes": [{"generator": "sphere"}], "objects": [{}], "pad": [)", "0,", 1 << 24, "0]}");
  // 256 MB more than in use: enough for the text, not for its document.
  EXPECT_EXIT(read_under_memory_cap([&] { read_scene_json(path, mesh_from_spec); }, rlim_t(256) << 20),
              ::testing::ExitedWithCode(3), "huge.json: out of memory parsing its JSON");
}

TEST_F(Files, VCollideOutOfMemoryIsAnError) {
  SKIP_UNDER_SANITIZERS();
  const std::string path = write_repeated("big.inp", "1000000\n", "0 ", 9000000, "");  // 18 MB: a 72 MB mesh
  EXPECT_EXIT(read_under_memory_cap([&] { read_vcollide_meshes(path); }, rlim_t(48) << 20),
              ::testing::ExitedWithCode(3), "big.inp: out of memory reading its mesh blocks");
}

}  // namespace
}  // namespace collide
