/* The one contract both compilers see: the POD parameter block of the ray-cast kernel.
 *
 * Compiled as C++ (the host, engine/src/opencl/) and as OpenCL C 1.2 (kernels/). Only
 * fixed-width scalars and 4-wide arrays, explicit padding, no float3/bool/size_t: their
 * sizes differ between host and device. A test has the device report sizeof and the
 * offset of every member (VC_RENDER_PARAMS_MEMBERS) and compares them with the host's. */
#ifndef VOLCAST_KERNELS_SHARED_RAYCAST_PARAMS_H
#define VOLCAST_KERNELS_SHARED_RAYCAST_PARAMS_H

#ifdef __OPENCL_C_VERSION__
typedef uint vc_u32;
typedef int vc_i32;
typedef ulong vc_u64;
typedef float vc_f32;
#else
#include <cstdint>
typedef std::uint32_t vc_u32;
typedef std::int32_t vc_i32;
typedef std::uint64_t vc_u64;
typedef float vc_f32;
#endif

/* Values of the enumerated members */
#define VC_PROJECTION_ORTHOGRAPHIC 0
#define VC_PROJECTION_PERSPECTIVE 1
#define VC_INTERPOLATION_NEAREST 0
#define VC_INTERPOLATION_TRILINEAR 1
#define VC_INTERPOLATION_CATMULL_ROM 2
#define VC_INTERPOLATION_BSPLINE 3
#define VC_TRANSFER_POINTS 0
#define VC_TRANSFER_LABELS 1
#define VC_TRANSFER_BOXES 2  /* 2D boxes over value and gradient magnitude (model 5(f)) */
#define VC_TRANSFER_BY_LABEL 3  /* control points picked by a label volume (model 5(g)) */
#define VC_MODE_COMPOSITE 0
#define VC_MODE_ISOSURFACE 1
#define VC_MODE_MIP 2
#define VC_MODE_MINIP 3
#define VC_MODE_AVERAGE 4
#define VC_MODEL_COOK_TORRANCE 0
#define VC_MODEL_BLINN_PHONG 1
#define VC_QUADRATURE_MIDPOINT 0
#define VC_QUADRATURE_LEFT 1
#define VC_QUADRATURE_JITTERED 2
#define VC_PRECLASSIFIED_OFF 0
#define VC_PRECLASSIFIED_PRE 1
#define VC_PRECLASSIFIED_WEIGHTED 2
#define VC_CROP_NONE 0
#define VC_CROP_KEEP 1
#define VC_CROP_INVERT 2
#define VC_MAX_CLIP_PLANES 8
#define VC_LIGHT_POINT 0
#define VC_LIGHT_DIRECTIONAL 1
/* The deepest Whitted recursion: the isosurface kernel's explicit stack holds this + 1 rays
 * (the host's kMaxDepthLimit, tied to it by a static_assert in kernel_params.cpp) */
#define VC_MAX_DEPTH_LIMIT 8
/* The most volumes one ray marches (model 14; the host's kMaxVolumes, tied to it by a
 * static_assert in several_volumes.cpp) */
#define VC_MAX_VOLUMES 4
/* The integers a volume has in the several volumes' vint (drivers/volumes.cl; the host's
 * VolumesTables::add pushes them, checked against this) */
#define VC_VOLUME_INTS 18
/* The side of a uniform-block cell in voxels, 2^VC_BLOCK_SHIFT (the host's kUniformBlock) */
#define VC_BLOCK_SHIFT 3
/* Skipping flags along rays (the host's kSkipRunBase and octant_skip_distances), one set per
 * octant of ray directions: 1..R a transparent block whose forward cube of R blocks a side is
 * transparent, VC_SKIP_RUN_BASE + R - 1 a non-transparent one whose forward cube is too */
#define VC_SKIP_RUN_BASE 128

/* Voxel types, for -DVC_DTYPE=... */
#define VC_DTYPE_UINT8 0
#define VC_DTYPE_UINT16 1
#define VC_DTYPE_INT16 2
#define VC_DTYPE_FLOAT32 3
#define VC_DTYPE_HALF 4     /* IEEE binary16, read with vload_half (storage half) */

/* The parameter block in one small struct per concept, each read by the kernel's code for
 * that concept (p->grid.dims, p->march.step, p->material.ks, ...); positions are box-centred:
 * world minus the box centre (docs/model.md section 2, anchoring) */
typedef struct VcGridParams {
  vc_u64 dims[4];              /* nx, ny, nz, unused */
  vc_f32 box_lo[4];            /* the volume box */
  vc_f32 box_hi[4];
  vc_f32 origin[4];            /* voxel (0,0,0) */
  vc_f32 spacing[4];           /* world units per voxel */
  vc_i32 interpolation;        /* VC_INTERPOLATION_* */
  vc_f32 image_scale;          /* sampler image: value = read_imagef(...).x * image_scale */
} VcGridParams;

typedef struct VcCameraParams {
  vc_f32 anchor[4];            /* c' = eye - D w: rays are anchored on the plane through the box centre */
  vc_f32 u[4];                 /* image right */
  vc_f32 v[4];                 /* image up */
  vc_f32 w[4];                 /* towards the eye */
  vc_f32 aspect;               /* width / height */
  vc_f32 half_height;          /* orthographic: view_height / 2; perspective: tan(fov_y / 2) */
  vc_f32 anchor_distance;      /* D = (eye - box centre) . w, signed */
  vc_i32 width;                /* image size, pixels */
  vc_i32 height;
  vc_i32 projection;           /* VC_PROJECTION_* */
} VcCameraParams;

typedef struct VcMarchParams {
  vc_f32 background[4];        /* r, g, b, unused */
  vc_f32 step;                 /* world units */
  vc_f32 early_termination;    /* stop once 1 - T >= this */
  vc_f32 epsilon;              /* start offset of secondary and shadow rays, world units */
  vc_f32 iso_value;
  vc_i32 mode;                 /* VC_MODE_* */
  vc_i32 quadrature;           /* VC_QUADRATURE_* */
  vc_u32 seed;                 /* jittered quadrature */
  vc_i32 optical_depth;        /* 1: accumulate Kahan-summed optical depth, 0: the product */
  vc_i32 has_background;       /* 0 or 1 */
  vc_i32 iso_refinements;
  vc_i32 max_depth;            /* [0, VC_MAX_DEPTH_LIMIT] */
} VcMarchParams;

typedef struct VcTransferParams {
  vc_f32 opacity_unit_distance;
  vc_i32 kind;                 /* VC_TRANSFER_* */
  vc_i32 point_count;          /* control points (or 2D boxes: 4 values each) in tf_values / tf_colors */
  vc_i32 label_min;            /* labels: tf_colors[v - label_min] */
  vc_i32 label_count;
  vc_i32 preintegrated;        /* 1: pre-integrated classification from the table */
  vc_i32 preclassified;        /* VC_PRECLASSIFIED_*: the cell's classified voxels blended (model 5(e)) */
  vc_i32 pad;
} VcTransferParams;

typedef struct VcTableParams {  /* tabulated control points (model 5(d)) */
  vc_i32 size;                 /* N nodes; 0 exact evaluation */
  vc_f32 lo;                   /* node 0's value */
  vc_f32 scale;                /* (N - 1) / (x_hi - x_lo): node coordinate per value unit */
  vc_f32 visible_lo;           /* node coordinates q < this or >= visible_hi read two nodes */
  vc_f32 visible_hi;           /* of alpha 0: the sample is transparent, its rows need not be read */
} VcTableParams;

typedef struct VcPreintParams { /* pre-integration table */
  vc_i32 size;                 /* N x N entries */
  vc_f32 lo;                   /* the table's value range [lo, lo + (N - 1) / scale] */
  vc_f32 scale;                /* (N - 1) / (hi - lo) */
} VcPreintParams;

typedef struct VcShadeParams {
  vc_f32 ambient[4];           /* Ia: r, g, b, unused */
  vc_i32 shading;              /* 0 or 1 */
  vc_i32 shadows;              /* 0 or 1 */
  vc_i32 light_count;          /* lights in the lights buffer (2 float4 each) */
  vc_i32 specular_model;       /* VC_MODEL_* */
  vc_f32 gradient_threshold;   /* value units per world unit */
  vc_f32 shadow_step;          /* world units */
  vc_i32 precomputed_gradients; /* 1: the shading gradient from the precomputed differences (model 7) */
  vc_f32 gradient_unscale;     /* 1 / (2 s): gradient = trilinear(s D) gradient_unscale / spacing */
  vc_i32 occlusion_directions; /* ambient occlusion (model 7): N directions, 0 off (f = 1) */
  vc_f32 occlusion_radius;     /* R, world units */
  vc_i32 occlusion_first;      /* the first direction's float4 in the lights buffer */
  vc_i32 occlusion_pad;
} VcShadeParams;

typedef struct VcMaterialParams {
  vc_f32 ka, kd, ks, kt;
  vc_f32 roughness;            /* Beckmann m */
  vc_f32 f0;                   /* Schlick F0 */
  vc_f32 shininess;            /* Blinn-Phong exponent */
  vc_f32 ior;                  /* index of refraction of the region f > iso_value */
  vc_i32 transmitted_highlight; /* 1: kt Rt (N.H')^m of lights behind isosurfaces (model 9) */
  vc_i32 pad;
} VcMaterialParams;

typedef struct VcSkipParams {  /* empty-space skipping (model section 6) */
  vc_f32 lo[4];                /* the box of the non-transparent blocks, voxel coordinates, */
  vc_f32 hi[4];                /* widened by the rounding margin (lo > hi: every block transparent) */
  vc_i32 shift;                /* log2 of the block side; -1 off */
  vc_i32 blocks_x;             /* blocks per axis of the empty-block flags */
  vc_i32 blocks_y;
  vc_i32 in_ray;               /* 1: also skip transparent blocks along the ray (else the box only) */
  vc_i32 octant_blocks;        /* in_ray: the flags of one octant of directions (all blocks) */
  vc_i32 volumes_jump;         /* several volumes (-DVC_VOLUMES=1): 1 jumps over the blocks every volume has transparent */
  vc_i32 pad[2];
} VcSkipParams;

typedef struct VcClipParams {   /* clip planes and the crop box (model section 3), the host's depth (10) */
  vc_f32 planes[8][4];         /* n (unit), n . q: keep n . x >= n . q */
  vc_f32 crop_lo[4];           /* the crop box */
  vc_f32 crop_hi[4];
  vc_i32 plane_count;          /* 0 to 8 */
  vc_i32 crop;                 /* VC_CROP_*: none, keep the inside, cut it away */
  vc_i32 host_depth;           /* 1: primary rays end at the host's depth (host_depth buffer, model 10) */
  vc_i32 host_colour;          /* 1: the volume composites over the host's colour (host_rgba buffer) */
} VcClipParams;

typedef struct VcBrickParams {  /* bricks (model section 15); read with -DVC_BRICK=1 only */
  vc_f32 lo[4];                /* the owned box [lo, hi) in voxel coordinates of the whole grid */
  vc_f32 hi[4];                /* (+-1e30 at the grid's ends) */
  vc_f32 offset[4];            /* the brick's first voxel in the whole grid (integers) */
  vc_i32 last;                 /* 0: march the brick; 1: the pass after the last, writing the pixels */
  vc_i32 pad;
} VcBrickParams;

typedef struct VcRenderParams {
  VcGridParams grid;           /* first: its 64-bit dims set the alignment */
  VcCameraParams camera;
  VcMarchParams march;
  VcTransferParams transfer;
  VcTableParams table;
  VcPreintParams preint;
  VcShadeParams shade;
  VcMaterialParams material;
  VcSkipParams skip;
  VcClipParams clip;
  VcBrickParams brick;
  vc_i32 pad;                  /* unused: the size a multiple of 8 */
} VcRenderParams;

/* X(member) for every member, in order: the layout test walks this list on both sides. */
#define VC_RENDER_PARAMS_MEMBERS(X)                                                                  \
  X(grid.dims) X(grid.box_lo) X(grid.box_hi) X(grid.origin) X(grid.spacing) X(grid.interpolation)     \
  X(grid.image_scale) X(camera.anchor) X(camera.u) X(camera.v) X(camera.w) X(camera.aspect)           \
  X(camera.half_height) X(camera.anchor_distance) X(camera.width) X(camera.height)                    \
  X(camera.projection) X(march.background) X(march.step) X(march.early_termination) X(march.epsilon)  \
  X(march.iso_value) X(march.mode) X(march.quadrature) X(march.seed) X(march.optical_depth)           \
  X(march.has_background) X(march.iso_refinements) X(march.max_depth) X(transfer.opacity_unit_distance) \
  X(transfer.kind) X(transfer.point_count) X(transfer.label_min) X(transfer.label_count)              \
  X(transfer.preintegrated) X(transfer.preclassified) X(transfer.pad) X(table.size) X(table.lo) X(table.scale) X(table.visible_lo)              \
  X(table.visible_hi) X(preint.size) X(preint.lo) X(preint.scale) X(shade.ambient) X(shade.shading)    \
  X(shade.shadows) X(shade.light_count) X(shade.specular_model) X(shade.gradient_threshold)           \
  X(shade.shadow_step) X(shade.precomputed_gradients) X(shade.gradient_unscale) X(shade.occlusion_directions) \
  X(shade.occlusion_radius) X(shade.occlusion_first) X(shade.occlusion_pad) X(material.ka)        \
  X(material.kd) X(material.ks) X(material.kt) X(material.roughness) X(material.f0)                  \
  X(material.shininess) X(material.ior) \
  X(material.transmitted_highlight) X(material.pad) X(skip.lo) X(skip.hi) X(skip.shift) X(skip.blocks_x)          \
  X(skip.blocks_y) X(skip.in_ray) X(skip.octant_blocks) X(skip.volumes_jump) X(skip.pad) X(clip.planes) X(clip.crop_lo) X(clip.crop_hi) X(clip.plane_count)        \
  X(clip.crop) X(clip.host_depth) X(clip.host_colour) X(brick.lo) X(brick.hi) X(brick.offset) X(brick.last)    \
  X(brick.pad) X(pad)

#endif /* VOLCAST_KERNELS_SHARED_RAYCAST_PARAMS_H */
