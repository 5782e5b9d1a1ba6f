// Data-parallel rendering over MPI (docs/scaling.md, "MPI"): `mpirun -np N volcast render`.
// Each rank marches one brick of an N-brick grid on its own OpenCL device; the ranks' pixel
// states are composited front to back by MPI itself (a non-commutative "over" MPI_Op in
// MPI_Reduce_scatter_block over a communicator ordered front to back for the frame), then
// gathered to rank 0, which writes the image. Built where MPI is found (VOLCAST_WITH_MPI).
#pragma once

#include <memory>
#include <string>

#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast::mpi {

// Whether an MPI launcher started this process (Open MPI, PMI or PMIx in the environment)
bool launched();

// MPI_Init to MPI_Finalize. abort() prints the message as this rank's and ends every rank
// with exit status 1 (MPI_Abort), so no rank waits for a failed one.
class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  [[noreturn]] void abort(const std::string& message) const;

 private:
  int rank_ = 0, size_ = 1;
};

// The scene file as this rank holds it: only its brick's voxels where the scene allows
// (load_scene_brick: one raw file, a given transfer function), else the whole volume, with
// the reason in *whole_because
Scene load_scene(const Session& session, const std::string& path, std::string* whole_because);

// Throws InputError on every rank unless every rank holds the same scene and frames: the
// volume's grid and type, the camera, the transfer function, the render settings, the lights
// and material, and `frames` (the batch, time step and shard as this rank will render them),
// each compared by a hash of its text over the communicator (ranks started with other
// arguments hung in a collective or composited a wrong image). The message names what
// differs and this rank's value. Every rank calls it, before any output is checked.
void check_ranks_agree(const Session& session, const Scene& scene, const std::string& frames);

// The slowest rank's `seconds` (every rank calls it)
double slowest(const Session& session, double seconds);

// The renderer of a data-parallel frame: every rank calls render() with the same scene;
// rank 0's result is the frame, the others' an empty image. With `verbose`, rank 0 prints
// each phase's time (the slowest rank's) and every rank's peak memory.
std::unique_ptr<Renderer> make_renderer(const OpenClOptions& options, const Session& session, bool verbose);

}  // namespace volcast::mpi
