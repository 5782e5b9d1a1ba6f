/* kernels/shared/lanes.h (kernels/raycast.cl includes it after raycast_params.h; embedded at
 * build time). The lanes of the packet drivers (drivers/packets_*.cl, drivers/volumes_packets.cl
 * and the vector forms of stages/shade.cl): VC_LANES rays per work-item, one ray a lane, 8 or 16
 * (the host's -DVC_LANES, chosen per device: OpenClOptions::packet_lanes, docs/performance.md),
 * in vectors of VC_LANES components. One source serves both widths: floatN, intN, uintN and
 * ushortN are the vector types of that width, and OpenCL's built-ins of it are named likewise
 * (vloadN, convert_intN, as_uintN, ...), as the OpenCL specification writes gentypen. */
#ifndef VOLCAST_KERNELS_SHARED_LANES_H
#define VOLCAST_KERNELS_SHARED_LANES_H

#ifndef VC_LANES
#define VC_LANES 8
#endif

#if VC_LANES == 8
#define floatN float8
#define intN int8
#define uintN uint8
#define ushortN ushort8
#define vloadN vload8
#define vstoreN vstore8
#define convert_floatN convert_float8
#define convert_intN convert_int8
#define convert_intN_sat convert_int8_sat
#define convert_uintN convert_uint8
#define as_floatN as_float8
#define as_intN as_int8
#define as_uintN as_uint8
/* A vector of type T built lane by lane: E(a, v.s0), ..., E(a, v.s7) for an index vector v */
#define VC_EACH_LANE(T, E, a, v)                                                                              \
  ((T)(E(a, (v).s0), E(a, (v).s1), E(a, (v).s2), E(a, (v).s3), E(a, (v).s4), E(a, (v).s5), E(a, (v).s6),     \
       E(a, (v).s7)))
/* Each lane's index, and its bit (lane l: 1 << l) */
#define VC_LANE_INDEX ((intN)(0, 1, 2, 3, 4, 5, 6, 7))
#define VC_LANE_BIT ((intN)(1, 2, 4, 8, 16, 32, 64, 128))
#elif VC_LANES == 16
#define floatN float16
#define intN int16
#define uintN uint16
#define ushortN ushort16
#define vloadN vload16
#define vstoreN vstore16
#define convert_floatN convert_float16
#define convert_intN convert_int16
#define convert_intN_sat convert_int16_sat
#define convert_uintN convert_uint16
#define as_floatN as_float16
#define as_intN as_int16
#define as_uintN as_uint16
#define VC_EACH_LANE(T, E, a, v)                                                                              \
  ((T)(E(a, (v).s0), E(a, (v).s1), E(a, (v).s2), E(a, (v).s3), E(a, (v).s4), E(a, (v).s5), E(a, (v).s6),     \
       E(a, (v).s7), E(a, (v).s8), E(a, (v).s9), E(a, (v).sa), E(a, (v).sb), E(a, (v).sc), E(a, (v).sd),      \
       E(a, (v).se), E(a, (v).sf)))
#define VC_LANE_INDEX ((intN)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))
#define VC_LANE_BIT                                                                                           \
  ((intN)(1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384, 32768))
#else
#error "VC_LANES (rays per packet) is 8 or 16"
#endif

/* Element k of an array a, for VC_EACH_LANE */
#define VC_AT(a, k) (a)[k]

#endif /* VOLCAST_KERNELS_SHARED_LANES_H */
