/* kernels/stages/config.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * The kernel's build switches (specialised or read from the parameters), voxel and index types,
 * math options, and the per-ray view of the volume and its tables (vc_grid). */
#if VC_DTYPE == VC_DTYPE_UINT8
typedef uchar vc_voxel;
typedef uchar16 vc_voxel16;
#elif VC_DTYPE == VC_DTYPE_UINT16
typedef ushort vc_voxel;
typedef ushort16 vc_voxel16;
#elif VC_DTYPE == VC_DTYPE_INT16
typedef short vc_voxel;
typedef short16 vc_voxel16;
#elif VC_DTYPE == VC_DTYPE_FLOAT32
typedef float vc_voxel;
typedef float16 vc_voxel16;
#elif VC_DTYPE == VC_DTYPE_HALF
typedef half vc_voxel; /* only behind a pointer, read with vload_half: no cl_khr_fp16 needed */
#else
#error "VC_DTYPE must name a voxel type"
#endif

/* Voxel i of the buffer, as float */
#if VC_DTYPE == VC_DTYPE_HALF
#define vc_load(ptr, i) vload_half((i), (ptr))
#else
#define vc_load(ptr, i) ((float)(ptr)[i])
#endif

/* The sampler image travels as an extra parameter of every function taking the grid (an
 * image cannot be a struct member in OpenCL C) */
#ifndef VC_IMAGE
#define VC_IMAGE 0
#endif
#if VC_IMAGE
#if defined(VC_VOLUMES) && VC_VOLUMES
/* Several volumes (model 14): an image a volume (VC_MAX_VOLUMES of them, unused ones 1 voxel),
 * a volume's view naming its own (image_index) and its read's scale (image_scale) */
#define VC_IMG_KERNEL_PARAM \
  read_only image3d_t img0, read_only image3d_t img1, read_only image3d_t img2, read_only image3d_t img3
#define VC_IMG , img0, img1, img2, img3
#define VC_READ_IMAGE_WITH(g, sampler, c)                                                 \
  ((g)->image_index == 0   ? read_imagef(img0, sampler, c)                                 \
   : (g)->image_index == 1 ? read_imagef(img1, sampler, c)                                 \
   : (g)->image_index == 2 ? read_imagef(img2, sampler, c)                                 \
                           : read_imagef(img3, sampler, c))
#define VC_IMAGE_SCALE(g) ((g)->image_scale)
#else
#define VC_IMG_KERNEL_PARAM read_only image3d_t img
#define VC_IMG , img
#define VC_READ_IMAGE_WITH(g, sampler, c) read_imagef(img, sampler, c)
#define VC_IMAGE_SCALE(g) ((g)->p->grid.image_scale)
#endif
#define VC_IMG_PARAM , VC_IMG_KERNEL_PARAM
/* The device's trilinear filter (the samples), and the texel itself (pre-classification's
 * voxels, read exactly: model 5(e)) */
__constant sampler_t vc_linear = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_LINEAR;
__constant sampler_t vc_texel = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_NEAREST;
#define VC_READ_IMAGE(g, c) VC_READ_IMAGE_WITH(g, vc_linear, c)
#else
#define VC_IMG_PARAM
#define VC_IMG
#endif

#ifndef VC_SPECIALISED
#define VC_SPECIALISED 0
#endif
#ifndef VC_BRICK
#define VC_BRICK 0
#endif

#if defined(VC_INDEX32) && VC_INDEX32
typedef uint vc_index;
#else
typedef ulong vc_index;
#endif

#if VC_SPECIALISED
#define VC_IS_PERSPECTIVE(p) (VC_PERSPECTIVE)
#define VC_IS_TRILINEAR(p) (VC_TRILINEAR)
#define VC_IS_CUBIC(p) (VC_CUBIC != 0)
#define VC_IS_BSPLINE(p) (VC_CUBIC == 2)
#define VC_IS_LABELS(p) (VC_LABELS)
#ifndef VC_BOXES
#define VC_BOXES 0
#endif
#define VC_IS_BOXES(p) (VC_BOXES)
#ifndef VC_BY_LABEL
#define VC_BY_LABEL 0
#endif
#define VC_IS_BY_LABEL(p) (VC_BY_LABEL)
#define VC_IS_PREINTEGRATED(p) (VC_PREINTEGRATED)
#ifndef VC_PRECLASSIFIED
#define VC_PRECLASSIFIED 0
#endif
#define VC_PRECLASSIFIED_OF(p) (VC_PRECLASSIFIED)
#ifndef VC_VALUE_ROWS
#define VC_VALUE_ROWS 0
#endif
#define VC_HAS_VALUE_ROWS(p) (VC_VALUE_ROWS)
#define VC_HAS_SKIP(p) (VC_SKIP != 0)
#define VC_SKIP_IN_RAY(p) (VC_SKIP == 2)
#define VC_HAS_BACKGROUND(p) (VC_BACKGROUND)
#define VC_MODE_OF(p) (VC_MODE)
#define VC_HAS_SHADING(p) (VC_SHADING)
#define VC_HAS_SHADOWS(p) (VC_SHADOWS)
#define VC_IS_COOK_TORRANCE(p) (VC_COOK_TORRANCE)
#define VC_HAS_REFLECT(p) (VC_REFLECT)
#define VC_HAS_REFRACT(p) (VC_REFRACT)
#define VC_QUADRATURE_OF(p) (VC_QUADRATURE)
#define VC_IS_OPTICAL_DEPTH(p) (VC_OPTICAL_DEPTH)
#define VC_IS_TABLE(p) (VC_TABLE)
#define VC_HAS_GRADIENTS(p) (VC_GRADIENTS)
#ifndef VC_OCCLUSION
#define VC_OCCLUSION 0
#endif
#define VC_HAS_OCCLUSION(p) (VC_OCCLUSION)
#ifndef VC_CLIP
#define VC_CLIP 0
#endif
#define VC_HAS_CLIP(p) (VC_CLIP)
#ifndef VC_HOST_DEPTH
#define VC_HOST_DEPTH 0
#endif
#ifndef VC_HOST_COLOUR
#define VC_HOST_COLOUR 0
#endif
#define VC_HAS_HOST_DEPTH(p) (VC_HOST_DEPTH)
#define VC_HAS_HOST_COLOUR(p) (VC_HOST_COLOUR)
#else
#define VC_IS_PERSPECTIVE(p) ((p)->camera.projection == VC_PROJECTION_PERSPECTIVE)
#define VC_IS_TRILINEAR(p) ((p)->grid.interpolation == VC_INTERPOLATION_TRILINEAR)
#define VC_IS_CUBIC(p) ((p)->grid.interpolation == VC_INTERPOLATION_CATMULL_ROM || (p)->grid.interpolation == VC_INTERPOLATION_BSPLINE)
#define VC_IS_BSPLINE(p) ((p)->grid.interpolation == VC_INTERPOLATION_BSPLINE)
#define VC_IS_LABELS(p) ((p)->transfer.kind == VC_TRANSFER_LABELS)
#define VC_IS_BOXES(p) ((p)->transfer.kind == VC_TRANSFER_BOXES)
#define VC_IS_BY_LABEL(p) ((p)->transfer.kind == VC_TRANSFER_BY_LABEL)
#define VC_IS_PREINTEGRATED(p) ((p)->transfer.preintegrated != 0)
#define VC_PRECLASSIFIED_OF(p) ((p)->transfer.preclassified)
#define VC_HAS_VALUE_ROWS(p) \
  ((p)->transfer.preclassified != 0 && (p)->transfer.kind == VC_TRANSFER_POINTS && (p)->transfer.label_count > 0)
#define VC_HAS_SKIP(p) ((p)->skip.shift >= 0)
#define VC_SKIP_IN_RAY(p) ((p)->skip.in_ray != 0)
#define VC_HAS_BACKGROUND(p) ((p)->march.has_background != 0)
#define VC_MODE_OF(p) ((p)->march.mode)
#define VC_HAS_SHADING(p) ((p)->shade.shading != 0)
#define VC_HAS_SHADOWS(p) ((p)->shade.shadows != 0)
#define VC_IS_COOK_TORRANCE(p) ((p)->shade.specular_model == VC_MODEL_COOK_TORRANCE)
#define VC_HAS_REFLECT(p) ((p)->material.ks > 0.0f)
#define VC_HAS_REFRACT(p) ((p)->material.kt > 0.0f)
#define VC_QUADRATURE_OF(p) ((p)->march.quadrature)
#define VC_IS_OPTICAL_DEPTH(p) ((p)->march.optical_depth != 0)
#define VC_IS_TABLE(p) ((p)->table.size > 0)
#define VC_HAS_GRADIENTS(p) ((p)->shade.precomputed_gradients != 0)
#define VC_HAS_OCCLUSION(p) ((p)->shade.occlusion_directions > 0)
#define VC_HAS_CLIP(p) ((p)->clip.plane_count > 0 || (p)->clip.crop != VC_CROP_NONE)
#define VC_HAS_HOST_DEPTH(p) ((p)->clip.host_depth != 0)
#define VC_HAS_HOST_COLOUR(p) ((p)->clip.host_colour != 0)
#endif

/* Kernel math (docs/model.md): native_ functions of implementation-defined accuracy */
#if defined(VC_NATIVE_MATH) && VC_NATIVE_MATH
#define vc_exp native_exp
#define vc_sqrt sqrt
#define vc_powr native_powr
#define vc_expm1(x) (native_exp(x) - 1.0f)
#define vc_log1p(x) native_log(1.0f + (x))
#else
#define vc_exp exp
#define vc_sqrt sqrt
#define vc_powr powr
#define vc_expm1 expm1
#define vc_log1p log1p
#endif

typedef __constant const VcRenderParams* vc_params;

/* Everything a ray needs: the volume, its geometry and the tables, set up once per work-item */
typedef struct {
  vc_params p;
  __global const vc_voxel* data;
  __global const float* tf_values;     /* control point values (points) */
  __global const float4* tf_colors;    /* control point or label RGBA, straight */
  __global const float4* tf_full_step; /* labels, or the table's nodes (model 5(d)): premultiplied RGBA of one full step */
  __global const float4* lights;       /* 2 per light: (position or to_light, type), (intensity) */
  vc_index nx, nxy;
  vc_index last_voxel; /* nx ny nz - 1 */
  float3 q_max;        /* n - 1 per axis: the clamp of voxel coordinates */
  float3 cell_max;     /* max(n - 2, 0): the last cell origin trilinear may use */
  float3 grid_origin;  /* world */
  float3 inv_spacing;  /* voxels per world unit */
  float3 box_lo, box_hi;
  float3 background;   /* 0 without one */
  float inv_unit;      /* 1 / opacity_unit_distance */
  int label_min, label_max;  /* labels: table rows are value - label_min in [0, label_max] */
  __global const uchar* uniform_blocks;  /* shading: 1 where a block's gradient is exactly 0 */
  __global const float* tf_log1m;        /* labels or table nodes: log(1 - a) per row (shadow rays) */
  float log_shadow_stop;                 /* log(1 - early_termination): shadow rays stop below */
  int blocks_x, blocks_y;                /* blocks of VC_BLOCK voxels per axis */
  __global const float4* preint;         /* pre-integration table: premultiplied RGBA, N x N */
  __global const uchar* empty_blocks;    /* skipping: 1 where every sample of the block is transparent */
  __global const half* gradients;        /* precomputed: s D_x, s D_y, s D_z, 0 per voxel */
  __global const uchar* label_slots;     /* by label (model 5(g)): each voxel's slot */
  __global const int* slot_points;       /* by label: per slot, its first control point and their count */
#if defined(VC_VOLUMES) && VC_VOLUMES
  /* Several volumes (model 14, drivers/volumes.cl): every volume's voxels (float32, or half
   * under storage half), its integers and floats (vint, vflt), its transparent 8^3 blocks, how
   * many there are, every volume's precomputed gradients (4 halves a voxel) and, in a volume's
   * view, its own 1 / (2 s) */
  __global const vc_voxel* volume_voxels;
  __global const int* volume_ints;
  __global const float* volume_floats;
  __global const uchar* volume_empty;
  int volume_count;
  __global const half* volume_gradients;
  float gradient_unscale;
  int image_index;    /* the sampler image: which of the kernel's images is the view's volume */
  float image_scale;  /* ... and its read's scale (255 or 65535 for normalised integers, else 1) */
  int view_labels;    /* the view's volume is classified by a label map: sampled nearest (model 5(b)) */
#endif
} vc_grid;

/* Whether g samples labels: the scene's label map or, of several volumes (model 14), its view's
 * volume's, so sampled nearest and shaded by its trilinear field's differences (a bitwise or:
 * either may be a constant) */
#if defined(VC_VOLUMES) && VC_VOLUMES
#define VC_LABELS_AT(g) (VC_IS_LABELS((g)->p) | (g)->view_labels)
#else
#define VC_LABELS_AT(g) (VC_IS_LABELS((g)->p))
#endif

/* The precomputed gradients' 1 / (2 s) (model 7): the frame's, or, of several volumes, the
 * volume's own (model 14) */
#if defined(VC_VOLUMES) && VC_VOLUMES
#define VC_GRADIENT_UNSCALE(g) ((g)->gradient_unscale)
#else
#define VC_GRADIENT_UNSCALE(g) ((g)->p->shade.gradient_unscale)
#endif
