// tvcast-mpi: tvcast's rendering spread over MPI ranks (Open MPI), the same frames as one process.
//   mpirun -np N tvcast-mpi render STUDY.json [--decompose time|image] [render's options]
//   mpirun -np N tvcast-mpi batch STUDY.json [STUDY.json ...] [--out DIR] [--method M] [--threads N]
#include <cstdio>
#include <memory>

#include "command_line.h"
#include "core/memory.h"
#include "mpi_batch.h"
#include "mpi_context.h"
#include "mpi_render.h"

int main(int argc, char** argv) {
  using namespace tvcast;
  tuneAllocator();
  mpi::Context mpi(argc, argv);
  CLI::App app("tvcast-mpi — tvcast's rendering over MPI ranks: mpirun -np N tvcast-mpi COMMAND ...", "tvcast-mpi");
  app.set_version_flag("--version", std::string("tvcast-mpi ") + TVCAST_VERSION);
  app.require_subcommand(1);

  mpi::RenderJob render;
  CLI::App* r = app.add_subcommand("render", "render one study's frames over the ranks");
  render.flags.addTo(*r);
  std::string decompose = "time";
  r->add_option("--decompose", decompose,
                "time: runs of frames per rank (out of core: whole spans); image: rows of every frame per rank")
      ->check(CLI::IsMember({"time", "image"}))->capture_default_str();

  mpi::BatchJob batch;
  CLI::App* b = app.add_subcommand("batch", "render many studies, spread over the ranks (largest first)");
  b->add_option("STUDIES", batch.studies, "study files")->required();
  b->add_option("--out", batch.out, "write each study to DIR/<study name> (default: each study's own)")->type_name("DIR");
  b->add_option("--method", batch.method, "the method for every study")->type_name("M");
  b->add_option("--threads", batch.threads, "threads per rank")->type_name("N")->check(CLI::Range(0, 1024));
  b->add_flag("--no-gif", batch.noGif, "do not write animation.gif");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return mpi.rank() == 0 ? app.exit(e) : 0;
    if (mpi.rank() == 0) std::fprintf(stderr, "tvcast-mpi: %s (see tvcast-mpi --help)\n", e.what());
    return 2;
  }
  render.decomposition = decompose == "image" ? mpi::Decomposition::Image : mpi::Decomposition::Time;
  return r->parsed() ? mpi::renderOnRanks(render) : mpi::batchOnRanks(batch);
}
