#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include <glm/gtc/matrix_transform.hpp>

#include "core/folder_lock.h"
#include "nifti_writer.h"
#include "output/image_io.h"
#include "phantoms.h"
#include "transform_io.h"

namespace fs = std::filesystem;

namespace {
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("tvcast_cli_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                                        "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

int run(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string(TVCAST_BINARY) + " " + args + " >" + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

void writeStudy(const fs::path& p, const std::string& extra = "") {
  std::ofstream(p) << R"({"name": "tiny", "modalities": [{"kind": "SPECT",
    "source": {"phantom": "fireball", "size": 20, "frames": 3},
    "transfer_function": {"empty_threshold": 1, "opacity": [[1, 0], [255, 0.5]])" << extra << R"(}}],
    "render": {"width": 40, "height": 30}})";
}
}  // namespace

TEST(Cli, RendersFramesGifAndStats) {
  TempDir t;
  writeStudy(t.path / "s.json");
  const fs::path out = t.path / "out";
  ASSERT_EQ(run("render " + (t.path / "s.json").string() + " --out " + out.string() + " --method bf-sl2 --stats " +
                    (t.path / "stats.json").string() + " --float",
                t.path / "log"),
            0)
      << slurp(t.path / "log");
  for (int f = 0; f < 3; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.png", f);
    int w = 0, h = 0;
    const auto px = tvcast::readRgb8(out / name, w, h);
    EXPECT_EQ(w, 40);
    EXPECT_EQ(h, 30);
    EXPECT_TRUE(fs::exists(out / (std::string(name, 10) + ".exr")));
    if (f == 0) EXPECT_GT(*std::max_element(px.begin(), px.end()), 0);  // not black
  }
  EXPECT_EQ(tvcast::imageFrameCount(out / "animation.gif"), 3);
  const auto stats = nlohmann::json::parse(slurp(t.path / "stats.json"));
  EXPECT_EQ(stats["method"], "bf-sl2");
  ASSERT_EQ(stats["frames"].size(), 3u);
  EXPECT_GT(stats["frames"][0]["rays_cast"].get<int>(), 0);
  EXPECT_GT(stats["frames"][0]["samples"].get<long long>(), 0);
  EXPECT_GE(stats["preprocess_s"].get<double>(), 0.0);
  // Nothing but the outputs is left in the folder.
  int files = 0;
  for (const auto& e : fs::directory_iterator(out)) files += e.is_regular_file() ? 1 : 100;
  EXPECT_EQ(files, 3 + 3 + 1);
}

TEST(Cli, FrameRangeAndSize) {
  TempDir t;
  writeStudy(t.path / "s.json");
  ASSERT_EQ(run("render " + (t.path / "s.json").string() + " --out " + (t.path / "o").string() +
                    " --frames 1:2 --size 16x12 --threads 1",
                t.path / "log"),
            0)
      << slurp(t.path / "log");
  EXPECT_FALSE(fs::exists(t.path / "o/frame_0000.png"));
  int w = 0, h = 0;
  tvcast::readRgb8(t.path / "o/frame_0002.png", w, h);
  EXPECT_EQ(w, 16);
  EXPECT_EQ(h, 12);
  EXPECT_EQ(tvcast::imageFrameCount(t.path / "o/animation.gif"), 2);
}

TEST(Cli, BadStudyFailsWithItsPathAndWritesNothing) {
  TempDir t;
  writeStudy(t.path / "s.json", R"(, "colormap": "plasma-ish")");
  const fs::path out = t.path / "out";
  EXPECT_EQ(run("render " + (t.path / "s.json").string() + " --out " + out.string(), t.path / "log"), 1);
  const std::string log = slurp(t.path / "log");
  EXPECT_NE(log.find("s.json: /modalities/0/transfer_function/colormap: unknown value 'plasma-ish'"), std::string::npos)
      << log;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, BadFrameRangeWritesNothing) {
  TempDir t;
  writeStudy(t.path / "s.json");
  const fs::path out = t.path / "out";
  EXPECT_EQ(run("render " + (t.path / "s.json").string() + " --out " + out.string() + " --frames 2:9", t.path / "log"), 1);
  EXPECT_NE(slurp(t.path / "log").find("outside the study's frames 0:2"), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, UsageErrorsAndHelp) {
  TempDir t;
  EXPECT_EQ(run("--help", t.path / "log"), 0);
  EXPECT_NE(slurp(t.path / "log").find("tvcast render STUDY.json"), std::string::npos);
  EXPECT_EQ(run("--version", t.path / "log"), 0);
  EXPECT_EQ(run("render", t.path / "log"), 2);
  EXPECT_EQ(run("render x.json --method nope", t.path / "log"), 1);  // the study is read first
  EXPECT_EQ(run("frobnicate", t.path / "log"), 2);
  EXPECT_EQ(run("render /nonexistent.json", t.path / "log"), 1);
  EXPECT_NE(slurp(t.path / "log").find("/nonexistent.json: cannot open the study file"), std::string::npos);
}

// Every command's --help comes from its own definitions; a bad value names its option and the
// command's help, with exit code 2.
TEST(Cli, EveryCommandHasItsOwnHelp) {
  TempDir t;
  const std::vector<std::pair<std::string, std::string>> options = {
      {"render", "--memory-budget"}, {"info", "FILES"},       {"bench", "--sweep"},   {"simulate", "--fwhm"},
      {"register", "--moving"},      {"store", "--store"},     {"export", "--out"}};
  for (const auto& [command, option] : options) {
    ASSERT_EQ(run(command + " --help", t.path / "log"), 0) << command;
    const std::string log = slurp(t.path / "log");
    EXPECT_NE(log.find("tvcast " + command), std::string::npos) << log;
    EXPECT_NE(log.find(option), std::string::npos) << command << ": " << log;
    EXPECT_EQ(log.find("Exit codes"), std::string::npos) << command << ": the synopsis is the top level's";
  }
  EXPECT_EQ(run("frobnicate", t.path / "log"), 2);
  EXPECT_NE(slurp(t.path / "log").find("unknown command 'frobnicate'"), std::string::npos) << slurp(t.path / "log");
  EXPECT_EQ(run("bench x.json --repeat 0", t.path / "log"), 2);
  EXPECT_NE(slurp(t.path / "log").find("--repeat"), std::string::npos);
  EXPECT_NE(slurp(t.path / "log").find("tvcast bench --help"), std::string::npos) << slurp(t.path / "log");
}

TEST(Cli, ShippedStudiesParse) {
  TempDir t;
  for (const char* s : {"fireball", "movingball", "ch2bet-mr", "brain-spect", "brain-spect-mr", "brain-spect-left-hemisphere", "multiball", "fmri-over-mr", "brain-spect-mr-noisy", "brain-pet-mip"}) {
    const fs::path study = fs::path(TVCAST_SOURCE_DIR) / "studies" / (std::string(s) + ".json");
    // A tiny render of each shipped study proves it loads and renders.
    EXPECT_EQ(run("render " + study.string() + " --out " + (t.path / s).string() + " --size 24x24 --frames 0:0",
                  t.path / "log"),
              0)
        << slurp(t.path / "log");
  }
}

TEST(Cli, InfoPrintsTheTableOneRow) {
  TempDir t;
  writeStudy(t.path / "s.json");
  ASSERT_EQ(run("info " + (t.path / "s.json").string(), t.path / "log"), 0) << slurp(t.path / "log");
  const std::string log = slurp(t.path / "log");
  EXPECT_NE(log.find("Table 1: size 20x20x20  nb 1  nf 3  r_sel"), std::string::npos) << log;
  EXPECT_NE(log.find("the paper's Occup(TRL) formula"), std::string::npos);
  EXPECT_NE(log.find("decoded against raw frames"), std::string::npos);
  EXPECT_NE(log.find("frame 2: start 2.000 s, duration 1.000 s"), std::string::npos);
}

TEST(Cli, BenchRunsEveryMethodAndWritesJson) {
  TempDir t;
  writeStudy(t.path / "s.json");
  ASSERT_EQ(run("bench " + (t.path / "s.json").string() + " --size 32x24 --json " + (t.path / "b.json").string(),
                t.path / "log"),
            0)
      << slurp(t.path / "log");
  const std::string log = slurp(t.path / "log");
  for (const char* m : {"bf-sl1", "bf-sl2", "coh-sl1", "coh-sl2", "coh-sl3", "simul"})
    EXPECT_NE(log.find(m), std::string::npos) << m;
  const auto j = nlohmann::json::parse(slurp(t.path / "b.json"));
  ASSERT_EQ(j["methods"].size(), 6u);
  EXPECT_EQ(j["methods"][0]["gain"].get<double>(), 1.0);
  for (const auto& m : j["methods"]) {
    EXPECT_TRUE(m["identical_to_bf_sl1"].get<bool>()) << m["method"];
    EXPECT_EQ(m["per_frame"].size(), 3u);
  }
  EXPECT_TRUE(j["machine"].contains("cpu"));
}

// Every method renders the multimodal studies (several grids, a registration, an atlas region)
// with brute force's frames, bit for bit: bench exits 1 when any frame differs.
TEST(Cli, EveryMethodEqualsBruteForceOnTheShippedMultimodalStudies) {
  TempDir t;
  for (const char* s : {"brain-spect-mr", "brain-spect-left-hemisphere", "multiball", "fmri-over-mr", "brain-spect-mr-noisy",
                        "brain-pet-mip", "ch2bet-mr"}) {
    const fs::path study = fs::path(TVCAST_SOURCE_DIR) / "studies" / (std::string(s) + ".json");
    const fs::path json = t.path / (std::string(s) + ".json");
    ASSERT_EQ(run("bench " + study.string() + " --size 56x56 --json " + json.string(), t.path / "log"), 0)
        << s << ": " << slurp(t.path / "log");
    const auto j = nlohmann::json::parse(slurp(json));
    ASSERT_EQ(j["methods"].size(), 6u) << s;
    for (const auto& m : j["methods"]) EXPECT_TRUE(m["identical_to_bf_sl1"].get<bool>()) << s << " " << m["method"];
  }
}

TEST(Cli, CoherentMethodWritesTheSameFramesAsBruteForce) {
  TempDir t;
  writeStudy(t.path / "s.json");
  for (const char* m : {"bf-sl1", "coh-sl3", "simul"})
    ASSERT_EQ(run("render " + (t.path / "s.json").string() + " --method " + m + " --no-gif --out " +
                      (t.path / m).string(),
                  t.path / "log"),
              0);
  for (int f = 0; f < 3; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.png", f);
    EXPECT_EQ(slurp(t.path / "bf-sl1" / name), slurp(t.path / "coh-sl3" / name));
    EXPECT_EQ(slurp(t.path / "bf-sl1" / name), slurp(t.path / "simul" / name));
  }
}

TEST(Cli, InfoReadsNiftiFilesDirectly) {
  TempDir t;
  const std::string fmri = "/usr/lib/python3/dist-packages/nibabel/tests/data/functional.nii";
  ASSERT_EQ(run("info " + fmri, t.path / "log"), 0) << slurp(t.path / "log");
  const std::string log = slurp(t.path / "log");
  EXPECT_NE(log.find("17x21x3 float32, spacing 4 x 4 x 8 mm"), std::string::npos) << log;
  EXPECT_NE(log.find("frames 20"), std::string::npos);
  EXPECT_NE(log.find("frame 1: start 2.000 s, duration 2.000 s"), std::string::npos);
  EXPECT_EQ(run("info /nonexistent/brain.nii.gz", t.path / "log"), 1);
  EXPECT_NE(slurp(t.path / "log").find("/nonexistent/brain.nii.gz: no such file"), std::string::npos);
}

TEST(Cli, BadDataFileFailsNamingItAndWritesNothing) {
  TempDir t;
  std::ofstream(t.path / "s.json") << R"({"modalities": [{"kind": "MR", "source": {"nifti": "missing.nii.gz"}}]})";
  const fs::path out = t.path / "out";
  EXPECT_EQ(run("render " + (t.path / "s.json").string() + " --out " + out.string(), t.path / "log"), 1);
  EXPECT_NE(slurp(t.path / "log").find((t.path / "missing.nii.gz").string() + ": no such file"), std::string::npos)
      << slurp(t.path / "log");
  EXPECT_FALSE(fs::exists(out));
  std::ofstream(t.path / "s.json") << R"({"modalities": [{"kind": "MR", "source": {"dicom": "/usr/lib/python3/dist-packages/pydicom/data/test_files/rtstruct.dcm"}}]})";
  EXPECT_EQ(run("render " + (t.path / "s.json").string() + " --out " + out.string(), t.path / "log"), 1);
  EXPECT_NE(slurp(t.path / "log").find("rtstruct.dcm: "), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, ExportWritesTheFramesAndTheViewForAPeer) {
  TempDir t;
  writeStudy(t.path / "s.json");
  const fs::path out = t.path / "export";
  ASSERT_EQ(run("export " + (t.path / "s.json").string() + " --out " + out.string(), t.path / "log"), 0) << slurp(t.path / "log");
  const auto j = nlohmann::json::parse(slurp(out / "export.json"));
  EXPECT_EQ(j["width"].get<int>(), 40);
  EXPECT_EQ(j["frames"].get<int>(), 3);
  const auto& m = j["modalities"][0];
  ASSERT_EQ(m["files"].size(), 3u);
  EXPECT_EQ(fs::file_size(out / m["files"][2].get<std::string>()), 20u * 20u * 20u);  // uint8 voxels
  EXPECT_EQ(m["table"].size(), 256u);
  EXPECT_EQ(m["table"][0][1].get<double>(), 0.0);  // value 0 is empty: no opacity
  // Bad input: no output folder, an existing file is not overwritten by a failed export.
  EXPECT_EQ(run("export " + (t.path / "s.json").string(), t.path / "log"), 2);
  EXPECT_EQ(run("export /nonexistent.json --out " + (t.path / "x").string(), t.path / "log"), 1);
  EXPECT_FALSE(fs::exists(t.path / "x"));
}

TEST(Cli, AnOrbitingStudyRendersTheSameFramesWithEveryMethod) {
  TempDir t;
  std::ofstream(t.path / "s.json") << R"({"name": "orbit", "modalities": [{"kind": "SPECT",
    "source": {"phantom": "fireball", "size": 20, "frames": 4},
    "transfer_function": {"empty_threshold": 1, "opacity": [[1, 0], [255, 0.5]]},
    "transfer_function_changes": [{"frame": 2, "transfer_function": {"selection": [[120, 255]]}}]}],
    "camera": {"orbit_deg_per_frame": 20}, "render": {"width": 24, "height": 20}})";
  ASSERT_EQ(run("bench " + (t.path / "s.json").string() + " --json " + (t.path / "b.json").string(), t.path / "log"), 0)
      << slurp(t.path / "log");
  const auto bench = nlohmann::json::parse(slurp(t.path / "b.json"));
  for (const auto& m : bench["methods"])
    EXPECT_TRUE(m["identical_to_bf_sl1"].get<bool>()) << m["method"];
}

TEST(Cli, TheOutOfCoreStudyRendersAndEveryMethodEqualsBruteForce) {
  TempDir t;
  const fs::path study = fs::path(TVCAST_SOURCE_DIR) / "studies" / "movingball-ooc.json";
  const fs::path store = t.path / "store", json = t.path / "bench.json";
  ASSERT_EQ(run("bench " + study.string() + " --store " + store.string() + " --json " + json.string(), t.path / "log"), 0)
      << slurp(t.path / "log");
  const auto j = nlohmann::json::parse(slurp(json));
  EXPECT_TRUE(j["out_of_core"].get<bool>());
  EXPECT_GT(j["store"]["blocks"].get<int>(), 100);  // the tiny budget splits it into many blocks
  ASSERT_EQ(j["methods"].size(), 4u);
  for (const auto& m : j["methods"]) {
    EXPECT_TRUE(m["identical_to_bf_sl1"].get<bool>()) << m["method"];
    EXPECT_GT(m["blocks_rendered"].get<long long>(), 0) << m["method"];
  }
  // The coherent methods skip blocks none of whose pixels is due.
  EXPECT_GT(j["methods"][2]["blocks_skipped_unchanged"].get<long long>(),
            j["methods"][0]["blocks_skipped_unchanged"].get<long long>());
  // The store is reused, and a render from it writes its frames and block counts.
  ASSERT_EQ(run("render " + study.string() + " --store " + store.string() + " --out " + (t.path / "o").string() +
                    " --stats " + (t.path / "stats.json").string(),
                t.path / "log"),
            0)
      << slurp(t.path / "log");
  EXPECT_EQ(slurp(t.path / "log").find("building"), std::string::npos) << slurp(t.path / "log");
  EXPECT_TRUE(fs::exists(t.path / "o" / "frame_0011.png"));
  const auto stats = nlohmann::json::parse(slurp(t.path / "stats.json"));
  EXPECT_TRUE(stats["out_of_core"].get<bool>());
  long long skippedUnchanged = 0;
  for (const auto& f : stats["frames"]) skippedUnchanged += f["blocks_skipped_unchanged"].get<long long>();
  EXPECT_GT(skippedUnchanged, 0);  // coh-sl3 leaves blocks none of whose pixels is due
}

TEST(Cli, AShadedTimeVaryingStudyRendersOutOfCoreAsInCore) {
  // A lit SPECT phantom over spans of 2 frames and small blocks: the frames (PNG files) are the
  // in-core ones with every out-of-core method.
  TempDir t;
  const std::string modality = R"({"name": "tiny", "modalities": [{"kind": "SPECT",
    "source": {"phantom": "fireball", "size": 20, "frames": 5},
    "transfer_function": {"empty_threshold": 1, "opacity": [[1, 0], [255, 0.6]], "shading": true}}],
    "render": {"width": 48, "height": 40})";
  std::ofstream(t.path / "in.json") << modality << "}";
  std::ofstream(t.path / "ooc.json") << modality << R"(, "out_of_core": {"span_frames": 2, "block_bytes": "3K"}})";
  ASSERT_EQ(run("render " + (t.path / "in.json").string() + " --no-gif --out " + (t.path / "in").string(),
                t.path / "log"),
            0)
      << slurp(t.path / "log");
  for (const char* m : {"bf-sl1", "coh-sl3", "simul"}) {
    ASSERT_EQ(run("render " + (t.path / "ooc.json").string() + " --method " + m + " --no-gif --store " +
                      (t.path / "store").string() + " --out " + (t.path / m).string(),
                  t.path / "log"),
              0)
        << slurp(t.path / "log");
    for (int f = 0; f < 5; ++f) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04d.png", f);
      ASSERT_TRUE(fs::exists(t.path / m / name)) << m << " " << name;
      EXPECT_EQ(slurp(t.path / "in" / name), slurp(t.path / m / name)) << m << " " << name;
    }
  }
}

TEST(Cli, OutOfCoreErrorsNameTheirSource) {
  TempDir t;
  writeStudy(t.path / "s.json");
  EXPECT_EQ(run("render " + (t.path / "s.json").string() + " --memory-budget lots --out " + (t.path / "o").string(),
                t.path / "log"),
            2);
  EXPECT_NE(slurp(t.path / "log").find("--memory-budget"), std::string::npos) << slurp(t.path / "log");
  // A budget too small for the image.
  EXPECT_EQ(run("render " + (t.path / "s.json").string() + " --memory-budget 10K --store " + (t.path / "st").string() +
                    " --out " + (t.path / "o").string(),
                t.path / "log"),
            1);
  EXPECT_NE(slurp(t.path / "log").find("memory budget"), std::string::npos) << slurp(t.path / "log");
  EXPECT_FALSE(fs::exists(t.path / "o"));
  // A bad out_of_core entry names the file and the JSON path.
  std::ofstream(t.path / "b.json") << R"({"modalities": [{"kind": "SPECT", "source": {"phantom": "fireball", "size": 20, "frames": 3}}],
    "out_of_core": {"memory_budget": "12Q"}})";
  EXPECT_EQ(run("render " + (t.path / "b.json").string(), t.path / "log"), 1);
  EXPECT_NE(slurp(t.path / "log").find("/out_of_core/memory_budget"), std::string::npos) << slurp(t.path / "log");
  // SL2 is not available out of core.
  EXPECT_EQ(run("render " + (t.path / "s.json").string() + " --memory-budget 64M --method bf-sl2 --store " +
                    (t.path / "st").string() + " --out " + (t.path / "o").string(),
                t.path / "log"),
            1);
  EXPECT_NE(slurp(t.path / "log").find("SL2"), std::string::npos) << slurp(t.path / "log");
}

// The shipped studies' frames say what they show; "annotations": false gives the bare frames,
// which are the rendered frames (as the float frames are in both).
TEST(Cli, AnnotationsAreDrawnUnlessTurnedOff) {
  TempDir t;
  for (const bool on : {true, false}) {
    std::ofstream(t.path / "s.json") << R"({"name": "tiny", "modalities": [{"kind": "SPECT",
      "source": {"phantom": "fireball", "size": 20, "frames": 3}}],
      "render": {"width": 240, "height": 200}, "output": {"gif": false, "annotations": )" << (on ? "true" : "false") << "}}";
    ASSERT_EQ(run("render " + (t.path / "s.json").string() + " --out " + (t.path / (on ? "on" : "off")).string() +
                      " --frames 1:1",
                  t.path / "log"),
              0)
        << slurp(t.path / "log");
  }
  int w = 0, h = 0, w2 = 0, h2 = 0;
  const auto lit = tvcast::readRgb8(t.path / "on" / "frame_0001.png", w, h);
  const auto bare = tvcast::readRgb8(t.path / "off" / "frame_0001.png", w2, h2);
  ASSERT_EQ(w, 240);
  ASSERT_EQ(w2, 240);
  ASSERT_EQ(h, h2);
  int differ = 0, middle = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t p = (std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3;
      if (lit[p] == bare[p] && lit[p + 1] == bare[p + 1] && lit[p + 2] == bare[p + 2]) continue;
      ++differ;
      if (x > w / 4 && x < 3 * w / 4 && y > h / 4 && y < 3 * h / 4) ++middle;
    }
  EXPECT_GT(differ, 300);
  EXPECT_EQ(middle, 0);
}

TEST(Cli, ASecondRunOnABusyOutputFolderOrStoreIsRefused) {
  TempDir t;
  writeStudy(t.path / "s.json");
  const fs::path out = t.path / "o";
  fs::create_directories(out);
  // A staging folder a run that died left behind.
  fs::create_directories(out / ".tvcast-partial-999999");
  std::ofstream(out / ".tvcast-partial-999999" / "frame_0000.png") << "half";
  const std::string render = "render " + (t.path / "s.json").string() + " --out " + out.string();
  {
    const tvcast::FolderLock other(out, "the test's lock");  // as another tvcast process would hold it
    EXPECT_NE(run(render, t.path / "log"), 0);
    EXPECT_NE(slurp(t.path / "log").find("is in use by another tvcast process"), std::string::npos) << slurp(t.path / "log");
    EXPECT_FALSE(fs::exists(out / "frame_0000.png"));
  }
  ASSERT_EQ(run(render, t.path / "log"), 0) << slurp(t.path / "log");
  EXPECT_TRUE(fs::exists(out / "frame_0000.png"));
  EXPECT_FALSE(fs::exists(out / ".tvcast-partial-999999"));  // removed by the run that held the folder
  // The block store is locked beside it while a run uses or builds it.
  const fs::path store = t.path / "st";
  const std::string ooc = render + " --memory-budget 1G --store " + store.string();
  {
    const tvcast::FolderLock other(t.path / ".st.tvcast-lock", "the test's lock");
    EXPECT_NE(run(ooc, t.path / "log"), 0);
    EXPECT_NE(slurp(t.path / "log").find("the block store " + store.string() + " is in use by another tvcast process"),
              std::string::npos)
        << slurp(t.path / "log");
    EXPECT_FALSE(fs::exists(store));
  }
  EXPECT_EQ(run(ooc, t.path / "log"), 0) << slurp(t.path / "log");
  EXPECT_TRUE(fs::exists(store / "manifest.json"));
}

TEST(Cli, StatsIntoAFolderFailsBeforeRenderingAndLeavesNothing) {
  TempDir t;
  writeStudy(t.path / "s.json");
  const fs::path stats = t.path / "statsdir";
  fs::create_directories(stats);
  EXPECT_NE(run("render " + (t.path / "s.json").string() + " --out " + (t.path / "o").string() + " --stats " + stats.string(),
                t.path / "log"),
            0);
  EXPECT_NE(slurp(t.path / "log").find(stats.string() + ": is a folder; the stats file is a file"), std::string::npos)
      << slurp(t.path / "log");
  EXPECT_FALSE(fs::exists(t.path / "o"));
  EXPECT_FALSE(fs::exists(stats.string() + ".partial"));
}

// tvcast register writes the same transform file for any --threads, one that undoes the shift.
TEST(Cli, RegisterWritesTheSameTransformForAnyThreadCount) {
  TempDir t;
  const tvcast::Volume fixed = tvcast::makeFireball(40, 1).frame(0);
  tvcast::Volume moving = fixed;
  const glm::dvec3 shift(2.0, -1.5, 1.0);  // mm
  moving.setWorldFromIndex(glm::translate(glm::dmat4(1.0), shift) * fixed.worldFromIndex());
  tvcast::writeNifti(t.path / "fixed.nii", {fixed});
  tvcast::writeNifti(t.path / "moving.nii", {moving});
  std::string files[2];
  for (int threads : {1, 3}) {
    const fs::path tfm = t.path / ("t" + std::to_string(threads) + ".tfm");
    ASSERT_EQ(run("register --fixed " + (t.path / "fixed.nii").string() + " --moving " + (t.path / "moving.nii").string() +
                      " -o " + tfm.string() + " --levels 1 --threads " + std::to_string(threads),
                  t.path / "log"),
              0)
        << slurp(t.path / "log");
    files[threads == 1 ? 0 : 1] = slurp(tfm);
    const glm::dmat4 m = tvcast::readTransformFile(tfm);  // fixed point -> moving point
    EXPECT_LT(glm::length(glm::dvec3(m[3]) - shift), 0.5) << threads << " threads";
  }
  EXPECT_FALSE(files[0].empty());
  EXPECT_EQ(files[0], files[1]);
}
