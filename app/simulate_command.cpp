// tvcast simulate spect|pet --out FILE.nii.gz: a SIMULATED dynamic brain SPECT or PET.
#include <cstdio>
#include <memory>

#include "atlas_labels.h"
#include "command_line.h"
#include "core/memory.h"
#include "nifti_loader.h"
#include "tracer_simulator.h"

namespace tvcast {

Command addSimulateCommand(CLI::App& tvcast) {
  struct Options {
    std::string kind, out;
    std::string atlas = "/usr/share/mricron/templates/aal.nii.gz", labels = "/usr/share/mricron/templates/aal.nii.txt";
    TracerSimulation sim;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      tvcast.add_subcommand("simulate", "write a SIMULATED dynamic brain SPECT/PET (4D NIfTI + BIDS sidecar)");
  cmd->add_option("KIND", o->kind, "spect or pet")->required()->check(CLI::IsMember({"spect", "pet"}));
  cmd->add_option("--out", o->out, "the 4D NIfTI file to write")->type_name("FILE.nii.gz")->required();
  cmd->add_option("--atlas", o->atlas, "the label atlas the tracer follows")->capture_default_str();
  cmd->add_option("--labels", o->labels, "the atlas's label names")->capture_default_str();
  cmd->add_option("--frames", o->sim.frames, "frames")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--size", o->sim.size, "voxels per side")->check(CLI::Range(2, 512))->capture_default_str();
  cmd->add_option("--spacing", o->sim.spacing_mm, "voxel spacing, mm")->check(CLI::Range(0.1, 50.0))->capture_default_str();
  cmd->add_option("--fwhm", o->sim.fwhm_mm, "the scanner's resolution (PSF FWHM), mm")
      ->check(CLI::Range(0.1, 100.0))
      ->capture_default_str();
  cmd->add_flag("--noise", o->sim.noise, "Poisson counting noise");
  cmd->add_option("--seed", o->sim.seed, "the noise's seed")->capture_default_str();
  return {cmd, [o] {
            o->sim.kind = o->kind == "spect" ? TracerSimulation::Kind::SPECT : TracerSimulation::Kind::PET;
            const Sequence atlas = loadNifti(o->atlas, inputMemoryLimit());
            writeSimulation(o->out, o->sim, atlas.frame(0), AtlasLabels::read(o->labels));
            std::printf("wrote %s (simulated %s, %d frames, %d^3 at %.2f mm) and its BIDS sidecar\n", o->out.c_str(),
                        o->kind.c_str(), o->sim.frames, o->sim.size, o->sim.spacing_mm);
            return 0;
          }};
}

}  // namespace tvcast
