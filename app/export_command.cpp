// tvcast export STUDY.json --out DIR: the frames, transfer functions and camera for a peer renderer.
#include <cstdio>
#include <memory>

#include "command_line.h"
#include "output/study_export.h"
#include "study_loader.h"

namespace tvcast {

Command addExportCommand(CLI::App& tvcast) {
  struct Options {
    std::string study, out;
    StudyOverrides overrides;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = tvcast.add_subcommand("export", "the frames, transfer functions and camera, for a peer renderer (bench/peers)");
  cmd->add_option("STUDY.json", o->study, "the study file")->required();
  cmd->add_option("--out", o->out, "the folder to write")->type_name("DIR")->required();
  o->overrides.addTo(*cmd, {"size"});
  return {cmd, [o] {
            Study study = Study::load(o->study);
            o->overrides.applyTo(study);
            exportStudy(loadStudy(study), o->out);
            std::printf("exported %s to %s\n", study.name.c_str(), o->out.c_str());
            return 0;
          }};
}

}  // namespace tvcast
