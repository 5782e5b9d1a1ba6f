/* volcast ray-cast kernel, OpenCL C 1.2: one work-item per pixel, docs/model.md.
 *
 * Written independently of the scalar oracle (engine/src/reference/); the helpers carry
 * the oracle's names with a vol_ prefix so the two can be read side by side. The host
 * specialises the program with build options:
 *   -DVC_DTYPE=VC_DTYPE_*       voxel type (always given)
 *   -DVC_IMAGE=1                the volume is a 3D image sampled with hardware linear
 *                               filtering (sampler image; trilinear only) instead of a buffer
 *   -DVC_SPECIALISED=1 with -DVC_PERSPECTIVE=0|1 -DVC_TRILINEAR=0|1 -DVC_CUBIC=0|1|2 (none,
 *       Catmull-Rom, B-spline) -DVC_LABELS=0|1 -DVC_PREINTEGRATED=0|1 -DVC_SKIP=0|1|2 (off, the
 *       box of the non-transparent blocks, and the blocks along the ray too)
 *       -DVC_BACKGROUND=0|1 -DVC_MODE=VC_MODE_* -DVC_SHADING=0|1 -DVC_SHADOWS=0|1
 *       -DVC_COOK_TORRANCE=0|1 -DVC_REFLECT=0|1 -DVC_REFRACT=0|1
 *                               compile in only what the scene uses; without
 *                               VC_SPECIALISED the kernel reads these from the parameters.
 *       -DVC_QUADRATURE=VC_QUADRATURE_* -DVC_OPTICAL_DEPTH=0|1 -DVC_TABLE=0|1 (control points
 *       tabulated, model 5(d)) -DVC_GRADIENTS=0|1 (precomputed shading gradients, model 7)
 *   -DVC_NATIVE_MATH=1          native_ exp/powr (and expm1, log1p from native exp/log) in
 *                               the opacity, shadow and shading code
 *   -DVC_INDEX32=1              voxel indices fit 32 bits (fewer than 2^32 voxels);
 *                               otherwise they are 64-bit, for volumes of any size.
 *   -DVC_PACKETS=1 -DVC_LANES=8|16  the packet drivers (drivers/packets_*.cl, CPU devices), VC_LANES
 *                               rays per work-item in vector lanes (shared/lanes.h; 8 unless given)
 *   -DVC_BRICK=1                the buffer holds one brick of the volume (model section 15):
 *                               composite and projection rays take the samples the brick owns
 *                               and continue the march state of the bricks before it
 *                               (brick_state; drivers/bricks.cl). */
#include "shared/raycast_params.h"
#include "shared/lanes.h"  /* (the packet drivers' lanes, -DVC_LANES=8|16) */

/* The stages, in the order each uses the ones before (docs/architecture.md) */
#include "stages/config.cl"
#include "stages/sample.cl"
#include "stages/classify.cl"
#include "stages/intervals.cl"
#include "stages/shade.cl"
#include "stages/isosurface.cl"
#include "stages/accumulate.cl"
#include "stages/march.cl"
#include "stages/project.cl"

/* The drivers over them */
#if VC_BRICK
#include "drivers/bricks.cl"
#endif
#include "drivers/one_ray.cl"
#if defined(VC_VOLUMES) && VC_VOLUMES  /* (the frames of several volumes only: the host builds it
                                          with -DVC_VOLUMES=1, for buffers or images) */
#include "drivers/volumes.cl"
#include "drivers/volumes_modes.cl"
#endif
#if defined(VC_PACKETS) && VC_PACKETS
#include "drivers/packets_sample.cl"
#include "drivers/packets_classify.cl"
#include "drivers/packets_shade.cl"
#include "drivers/packets_march.cl"
#if defined(VC_VOLUMES) && VC_VOLUMES  /* (several volumes in packets: the host adds -DVC_PACKETS=1) */
#include "drivers/volumes_packets.cl"
#endif
#endif
