// tvcast register --fixed F --moving M -o T.tfm: rigid or affine registration of M onto F.
#include <cstdio>
#include <memory>

#include "command_line.h"
#include "rigid_registration.h"
#include "transform_io.h"

namespace tvcast {

Command addRegisterCommand(CLI::App& tvcast) {
  struct Options {
    std::string fixed, moving, out;
    RegistrationOptions registration;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = tvcast.add_subcommand(
      "register", "rigid (or affine) Mattes-MI registration of M onto F (NIfTI or DICOM; 4D: the first frame); "
                  "writes an ITK transform file");
  cmd->add_option("--fixed", o->fixed, "the fixed image F")->type_name("F")->required();
  cmd->add_option("--moving", o->moving, "the moving image M")->type_name("M")->required();
  cmd->add_option("-o,--out", o->out, "the transform file to write (.tfm, .txt, .h5, .mat)")->type_name("T.tfm")->required();
  cmd->add_flag("--affine", o->registration.affine, "affine instead of rigid");
  cmd->add_option("--levels", o->registration.levels, "resolution levels")->type_name("N")->check(CLI::Range(1, 3))->capture_default_str();
  cmd->add_option("--threads", o->registration.threads, "ITK's threads (0: ITK's default); the transform does not depend on it")
      ->type_name("N")->check(CLI::Range(0, 256))->capture_default_str();
  return {cmd, [o] {
            const Sequence f = loadImage(o->fixed), m = loadImage(o->moving);
            const RegistrationResult r = registerVolumes(f.frame(0), m.frame(0), o->registration);
            writeTransformFile(o->out, r.fixedToMoving);
            std::printf("%s registration: Mattes MI %.4f -> %.4f (lower is better), %d iterations; wrote %s\n",
                        o->registration.affine ? "affine" : "rigid", r.metricBefore, r.metricAfter, r.iterations,
                        o->out.c_str());
            return 0;
          }};
}

}  // namespace tvcast
