// What a transfer-function edit makes again on the host (docs/model.md section 17): the
// transfer table, the blocks' flags (empty_blocks) and the octants' skip distances, each timed
// alone on a scene's volume (its block ranges of render.empty_space_block made once first).
//
// Usage: volcast_bench_edit_plan SCENE.json... [--runs N]
// Prints a markdown table of the fastest of N runs (default 15) per part, ms, on the machine's
// threads (and the distances also on one).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "block_distance.h"
#include "opencl/skipping.h"
#include "transfer_table.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

namespace {

template <class Fn>
double fastest_ms(int runs, Fn&& fn) {
  double best = 1e300;
  for (int i = 0; i < runs; ++i) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> scenes;
  int runs = 15;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else scenes.push_back(a);
  }
  if (scenes.empty()) {
    std::fprintf(stderr, "usage: volcast_bench_edit_plan SCENE.json... [--runs N]\n");
    return 2;
  }
  std::printf("| scene | blocks | table (ms) | flags (ms) | distances (ms) | distances, 1 thread (ms) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  try {
    for (const std::string& path : scenes) {
      const Scene s = load_scene(path);
      const ocl::BlockRanges r = ocl::block_ranges(*s.volume, s.render.empty_space_block);
      const std::pair<double, double> range = s.volume->range();
      const TransferTable table = build_transfer_table(s.transfer, range.first, range.second, s.render.step,
                                                       s.render.transfer_table);
      const std::vector<std::uint8_t> flags = ocl::empty_blocks(r, s, &table);
      const double t_table = fastest_ms(runs, [&] {
        build_transfer_table(s.transfer, range.first, range.second, s.render.step, s.render.transfer_table);
      });
      const double t_flags = fastest_ms(runs, [&] { ocl::empty_blocks(r, s, &table); });
      const double t_dist = fastest_ms(runs, [&] { octant_skip_distances(flags, r.nx, r.ny, r.nz); });
      const double t_one = fastest_ms(runs, [&] { octant_skip_distances(flags, r.nx, r.ny, r.nz, 1); });
      std::printf("| %s | %zu | %.2f | %.2f | %.2f | %.2f |\n", path.c_str(), flags.size(), t_table, t_flags, t_dist,
                  t_one);
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "volcast_bench_edit_plan: %s\n", e.what());
    return 1;
  }
  return 0;
}
