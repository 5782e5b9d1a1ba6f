// Data-parallel rendering over MPI (volcast_mpi.h).
#include "volcast_mpi.h"

#include <mpi.h>
#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <iterator>
#include <vector>

#include "app_support.h"
#include "volcast/error.h"

namespace volcast::mpi {

bool launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

Session::Session() {
  int ready = 0;
  MPI_Initialized(&ready);
  if (!ready) MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Session::~Session() {
  int done = 0;
  MPI_Finalized(&done);
  if (!done) MPI_Finalize();
}

void Session::abort(const std::string& message) const {
  std::cerr << "volcast: error (rank " << rank_ << " of " << size_ << "): " << message << std::endl;
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::exit(1);
}

Scene load_scene(const Session& session, const std::string& path, std::string* whole_because) {
  if (!path.empty()) {
    auto choose = [&](const Grid& whole) {
      const BrickGrid grid = bricks_for_count(whole.dims, session.size());
      const Brick b = grid.brick(session.rank(), whole.dims);
      return std::pair<Dims, Dims>{b.first, b.dims};
    };
    if (std::optional<Scene> brick = load_scene_brick(path, choose, whole_because)) return std::move(*brick);
  } else {
    *whole_because = "the scene is the built-in one";
  }
  return path.empty() ? default_scene() : volcast::load_scene(path);
}

namespace {

// FNV-1a, 64 bits: equal texts give equal hashes on every rank
std::uint64_t text_hash(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace

void check_ranks_agree(const Session& session, const Scene& scene, const std::string& frames) {
  // What every rank must hold alike, as text (the volume's voxels differ: a rank may hold its brick)
  const Grid g = scene.geometry();
  const nlohmann::json state = nlohmann::json::parse(scene_state_json(scene));
  std::vector<std::pair<std::string, std::string>> parts = {
      {"volume dims, spacing, origin and type",
       dims_text(g.dims) + ", " + vec_text(g.spacing) + ", " + vec_text(g.origin) + ", " + std::string(to_string(scene.volume->type()))},
      {"frames (--frames, --time, --shard)", frames}};
  for (const auto& [key, value] : state.items()) parts.push_back({"'" + key + "' (the scene's and the flags')", value.dump()});
  // The least of each hash and of its complement (the greatest) in one reduction
  std::vector<std::uint64_t> mine, least(2 * parts.size());
  for (const auto& part : parts) mine.push_back(text_hash(part.second));
  for (const auto& part : parts) mine.push_back(~text_hash(part.second));
  MPI_Allreduce(mine.data(), least.data(), int(mine.size()), MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
  std::string differ;
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (least[i] != ~least[parts.size() + i]) {
      const std::string& v = parts[i].second;
      differ += (differ.empty() ? "" : "; ") + parts[i].first + ", this rank's " +
                (v.size() > 300 ? v.substr(0, 300) + "..." : v);
    }
  if (!differ.empty())
    throw InputError("the " + std::to_string(session.size()) + " MPI ranks were not given the same scene and arguments: " +
                     differ + ". Every rank must render the same frames of the same scene (start them all with one "
                     "command line: mpirun -np N volcast render SCENE ...)");
}

double slowest(const Session&, double seconds) {
  double out = 0;
  MPI_Allreduce(&seconds, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// inout := in over inout, per pixel state of the render mode M (MPI's rule for a
// non-commutative operation: `in` comes from the lower rank, in front)
template <RenderMode M>
void over(void* in, void* inout, int* len, MPI_Datatype*) {
  std::vector<float> front(static_cast<float*>(in), static_cast<float*>(in) + std::size_t(*len) * kBrickStateFloats);
  composite_states(front.data(), static_cast<const float*>(inout), std::size_t(*len), M);
  std::memcpy(inout, front.data(), front.size() * sizeof(float));
}

// The modes' "over" operations, by RenderMode
constexpr MPI_User_function* kOver[] = {&over<RenderMode::composite>, &over<RenderMode::isosurface>,
                                        &over<RenderMode::mip>, &over<RenderMode::minip>, &over<RenderMode::average>};
static_assert(int(RenderMode::composite) == 0 && int(RenderMode::isosurface) == 1 && int(RenderMode::mip) == 2 &&
                  int(RenderMode::minip) == 3 && int(RenderMode::average) == 4,
              "kOver is indexed by RenderMode");

// This process's peak resident memory in MiB
double peak_mib() {
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // (KiB on Linux)
}

class MpiRenderer final : public Renderer {
 public:
  MpiRenderer(const OpenClOptions& options, const Session& session, bool verbose)
      : session_(session), marcher_(options), verbose_(verbose) {
    MPI_Type_contiguous(kBrickStateFloats, MPI_FLOAT, &pixel_);
    MPI_Type_commit(&pixel_);
    for (std::size_t m = 0; m < std::size(kOver); ++m)
      MPI_Op_create(kOver[m], 0, &over_[m]);  // 0: not commutative, applied in rank order
  }
  ~MpiRenderer() override {
    for (MPI_Op& op : over_) MPI_Op_free(&op);
    MPI_Type_free(&pixel_);
  }
  std::string name() const override { return "opencl (MPI)"; }

  // A rank holding one brick: the whole volume's value range from every rank's (and what is
  // sampled: half-rounded ends for storage half), the default gradient threshold from it, and
  // gradients on the fly (precomputed ones scale by the whole volume's largest difference)
  Scene whole_ranges(const Scene& given) const {
    if (!given.brick_of) return given;
    Scene s = given;
    auto b = std::make_shared<BrickOf>(*given.brick_of);
    const double mine[2] = {-b->value_range.first, b->value_range.second};
    double all[2];
    MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    b->value_range = {-all[0], all[1]};
    b->sample_range = b->value_range;
    if (s.render.storage == Storage::half && s.transfer.kind() != TransferFunction::Kind::labels)
      b->sample_range = {half_value(half_bits(float(b->value_range.first))), half_value(half_bits(float(b->value_range.second)))};
    s.brick_of = b;
    if (!s.render.gradient_threshold)
      s.render.gradient_threshold = default_gradient_threshold(b->value_range, b->whole.spacing);
    if (s.render.gradients == Gradients::automatic) s.render.gradients = Gradients::on_the_fly;
    return s;
  }
  void cancel() override {}

  RenderResult render(const Scene& given, const ProgressFn&) override {
    const int ranks = session_.size(), rank = session_.rank();
    const double t0 = now();
    const Scene scene = whole_ranges(given);
    // The grid of one brick a rank, and the ranks ordered front to back for this frame
    const Grid geometry = scene.geometry();
    const BrickGrid grid = bricks_for_count(geometry.dims, ranks);
    const std::vector<int> order = brick_order(grid, geometry, scene.camera);
    const int key = int(std::find(order.begin(), order.end(), rank) - order.begin());
    const int root = int(std::find(order.begin(), order.end(), 0) - order.begin());  // world rank 0 there
    MPI_Comm ordered;
    MPI_Comm_split(MPI_COMM_WORLD, 0, key, &ordered);
    // This rank's brick (brick index = world rank)
    RenderStats stats;
    std::vector<float> state;
    try {
      state = marcher_.march(scene, grid, rank, stats);
    } catch (const std::exception& e) {
      session_.abort(e.what());
    }
    const double t_march = now();
    // Padded to a whole block a rank; the padding is the start state
    const std::size_t pixels = std::size_t(scene.camera.width) * std::size_t(scene.camera.height);
    const std::size_t block = (pixels + std::size_t(ranks) - 1) / std::size_t(ranks);
    const float start[kBrickStateFloats] = {0, 0, 0, 1, 0, 0, INFINITY, 0};
    for (std::size_t i = pixels; i < block * std::size_t(ranks); ++i) state.insert(state.end(), start, start + kBrickStateFloats);
    std::vector<float> mine(block * kBrickStateFloats);
    MPI_Reduce_scatter_block(state.data(), mine.data(), int(block), pixel_, over_[std::size_t(scene.render.mode)], ordered);
    const double t_composite = now();
    std::vector<float> whole(rank == 0 ? block * std::size_t(ranks) * kBrickStateFloats : 0);
    MPI_Gather(mine.data(), int(block), pixel_, whole.data(), int(block), pixel_, root, ordered);
    const double t_gather = now();
    MPI_Comm_free(&ordered);
    RenderResult result;
    if (rank == 0) {
      whole.resize(pixels * kBrickStateFloats);
      try {
        result = marcher_.finish(scene, whole);
      } catch (const std::exception& e) {
        session_.abort(e.what());
      }
    }
    const double t_finish = now();
    // Each phase's slowest rank, and every rank's peak memory
    // (the march's host part: the crop, the upload, the skipping plan; then the kernel)
    const double host = std::max(0.0, stats.seconds - stats.kernel_seconds);
    double phases[6] = {t_march - t0, t_composite - t_march, t_gather - t_composite, t_finish - t_gather, host,
                        stats.kernel_seconds},
           slowest[6];
    MPI_Reduce(phases, slowest, 6, MPI_DOUBLE, MPI_MAX, 0, MPI_COMM_WORLD);
    const double peak = peak_mib();
    std::vector<double> peaks(std::size_t(rank == 0 ? ranks : 0));
    MPI_Gather(&peak, 1, MPI_DOUBLE, peaks.data(), 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    if (rank != 0) return result;
    result.stats.seconds = t_finish - t0;
    result.stats.kernel_seconds += stats.kernel_seconds;
    result.stats.build_seconds = stats.build_seconds;
    result.stats.upload_bytes = stats.upload_bytes;
    result.stats.bricks = grid.label();
    result.stats.backend = "opencl, " + std::to_string(ranks) + " MPI ranks";
    result.image.metadata.strings["bricks"] = grid.label();
    result.image.metadata.numbers["ranks"] = ranks;
    result.image.metadata.numbers["render_time_s"] = result.stats.seconds;
    if (verbose_) {
      std::fprintf(stderr,
                   "volcast: mpi: %d ranks, bricks %s; render %.3f s (upload %.3f s and march %.3f s: the slowest "
                   "rank's each), composite %.3f s, gather %.3f s, finish %.3f s; peak memory per rank:",
                   ranks, grid.label().c_str(), slowest[0], slowest[4], slowest[5], slowest[1], slowest[2], slowest[3]);
      for (double p : peaks) std::fprintf(stderr, " %.0f", p);
      std::fprintf(stderr, " MiB\n");
    }
    return result;
  }

 private:
  const Session& session_;
  BrickMarcher marcher_;
  bool verbose_;
  MPI_Datatype pixel_;
  MPI_Op over_[std::size(kOver)];
};

}  // namespace

std::unique_ptr<Renderer> make_renderer(const OpenClOptions& options, const Session& session, bool verbose) {
  return std::make_unique<MpiRenderer>(options, session, verbose);
}

}  // namespace volcast::mpi
