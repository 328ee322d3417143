// tvcast bench STUDY.json: the methods in one process on the same data (the paper's Table 2), in
// core or out of core, or (--sweep) speed against accuracy.
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include "accuracy_sweep.h"
#include "core/atomic_file.h"
#include "bench.h"
#include "command_line.h"
#include "ooc_bench.h"
#include "study_loader.h"

namespace tvcast {

namespace {

struct BenchCommandOptions {
  std::string study;
  std::optional<std::string> methods, json;
  int repeat = 1;
  bool sweep = false, quick = false;
  StudyOverrides overrides;
};

// --methods all | M,M,...
std::vector<Method> methodList(const std::optional<std::string>& text) {
  if (!text || *text == "all") return {std::begin(kAllMethods), std::end(kAllMethods)};
  std::vector<Method> out;
  std::stringstream ss(*text);
  std::string m;
  while (std::getline(ss, m, ',')) out.push_back(methodNamed(m, "--methods"));
  return out;
}

// The result, written whole or not at all; 1 when a method's frames differ from BF-SL1's.
int report(const nlohmann::json& result, const std::filesystem::path& out, bool sweep) {
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  tvcast::writeFileAtomically(out, result.dump(2) + "\n", "the benchmark JSON");
  std::printf("wrote %s\n", out.string().c_str());
  for (const auto& m : result[sweep ? "points" : "methods"])
    if (!m["identical_to_bf_sl1"].get<bool>()) {
      std::fprintf(stderr, "tvcast: error: %s frames differ from BF-SL1's\n", m["method"].get<std::string>().c_str());
      return 1;
    }
  return 0;
}

int runBenchCommand(const BenchCommandOptions& o) {
  Study study = Study::load(o.study);
  BenchOptions opt;
  opt.repeat = o.repeat;
  opt.methods = methodList(o.methods);
  const std::size_t memoryBudget = o.overrides.applyTo(study);
  const LoadedStudy d = loadStudy(study);
  nlohmann::json result;
  if (o.sweep) {
    SweepOptions so;
    so.quick = o.quick;
    so.errorImages = (o.json ? std::filesystem::path(*o.json).parent_path() : std::filesystem::path("out") / study.name) /
                     (study.name + "-errors");
    if (o.methods && *o.methods != "all") so.methods = opt.methods;
    result = runAccuracySweep(d, so);
  } else if (memoryBudget > 0 || study.outOfCore) {
    const OutOfCoreBenchResult r = runOutOfCoreBench(d, opt, memoryBudget);
    std::fputs(r.table().c_str(), stdout);
    result = r.toJson();
  } else {
    const BenchResult r = runBench(d, opt);
    std::fputs(r.table().c_str(), stdout);
    result = r.toJson();
  }
  const std::filesystem::path out = o.json ? std::filesystem::path(*o.json)
                                           : std::filesystem::path("out") / study.name / (o.sweep ? "sweep.json" : "bench.json");
  return report(result, out, o.sweep);
}

}  // namespace

Command addBenchCommand(CLI::App& tvcast) {
  auto o = std::make_shared<BenchCommandOptions>();
  CLI::App* cmd = tvcast.add_subcommand("bench", "run the methods in one process and print the paper's Table 2");
  cmd->add_option("STUDY.json", o->study, "the study file")->required();
  cmd->add_option("--methods", o->methods, "all | M,M,... (default: all)")->type_name("LIST");
  cmd->add_option("--repeat", o->repeat, "rounds of every method; each keeps its best")->type_name("N")->check(CLI::Range(1, 100));
  cmd->add_option("--json", o->json, "the JSON to write (default: out/<study>/bench.json, or sweep.json)")->type_name("FILE");
  cmd->add_flag("--sweep", o->sweep, "speed against accuracy instead (PSNR, SSIM against a fine reference)");
  cmd->add_flag("--quick", o->quick, "with --sweep: fewer settings");
  o->overrides.addTo(*cmd, {"size", "threads", "budget", "store", "simd"});
  return {cmd, [o] { return runBenchCommand(*o); }};
}

}  // namespace tvcast
