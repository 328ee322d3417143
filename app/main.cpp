// tvcast: ray-casting time-varying multimodal volumes with frame-to-frame coherence. The commands
// are CLI11 subcommands (command_line.h); each has its own --help from the same definitions.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "command_line.h"
#include "core/memory.h"

namespace {

// The synopsis under `tvcast --help`.
const char* kSynopsis = R"(usage:
  tvcast render STUDY.json [--method M] [--out DIR] [--size WxH] [--frames A:B] [--threads N]
                           [--float] [--stats FILE] [--no-gif] [--video mp4|webm] [--viewer]
                           [--memory-budget SIZE] [--store DIR]
  tvcast info STUDY.json | FILE.nii[.gz] [FILE ...] | DICOM_FOLDER | FILE.dcm
  tvcast bench STUDY.json [--methods all|M,M,...] [--repeat N] [--json FILE] [--size WxH] [--threads N]
                          [--sweep [--quick]] [--memory-budget SIZE] [--store DIR]
  tvcast simulate spect|pet --out FILE.nii.gz [--atlas AAL.nii.gz] [--labels AAL.txt] [--frames N]
                            [--size N] [--spacing MM] [--fwhm MM] [--noise] [--seed N]
  tvcast register --fixed F --moving M -o T.tfm [--affine] [--levels N]
  tvcast store STUDY.json [--memory-budget SIZE] [--store DIR]
  tvcast export STUDY.json --out DIR [--size WxH]
  tvcast study --bids DATASET --subject S [--session S] [--task T] [--run R] [--modality pet|func]
               [--anat T1w|none] [--register rigid|affine|none] -o STUDY.json
  tvcast COMMAND --help                 the options of one command

M is one of bf-sl1, bf-sl2, coh-sl1, coh-sl2, coh-sl3, simul. Outputs are written together, or
not at all. Exit codes: 0 done, 1 an error in the inputs (named with its file and JSON path),
2 a command line that cannot mean anything.)";

}  // namespace

int main(int argc, char** argv) {
  using namespace tvcast;
  tuneAllocator();
  CLI::App app("tvcast — ray-casting time-varying multimodal volumes with frame-to-frame coherence", "tvcast");
  app.set_version_flag("--version", std::string("tvcast ") + TVCAST_VERSION);
  app.require_subcommand(1);
  const std::vector<Command> commands = {addRenderCommand(app),   addInfoCommand(app),     addBenchCommand(app),
                                         addSimulateCommand(app), addRegisterCommand(app), addStoreCommand(app),
                                         addExportCommand(app),   addStudyCommand(app)};
  app.footer(kSynopsis);  // after the commands, which would inherit it
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::fputs(app.help().c_str(), stderr);
    return 2;
  }
  if (args[0] == "help") args[0] = "--help";
  const auto named = std::find_if(commands.begin(), commands.end(), [&](const Command& c) { return c.app->get_name() == args[0]; });
  if (named == commands.end() && args[0].rfind('-', 0) != 0) {
    std::fprintf(stderr, "tvcast: unknown command '%s' (see tvcast --help)\n", args[0].c_str());
    return 2;
  }
  const std::string helpCommand = named == commands.end() ? "tvcast --help" : "tvcast " + args[0] + " --help";
  try {
    std::reverse(args.begin(), args.end());  // CLI11 takes the arguments last first
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::fprintf(stderr, "tvcast: %s (see %s)\n", e.what(), helpCommand.c_str());
    return 2;
  }
  try {
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run();
    return 2;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "tvcast: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tvcast: error: %s\n", e.what());
    return 1;
  }
}
