// Writing a "spatial" bank: every plane's kernel in one of the formats of zpnlos_cl/storage.py,
// chosen when the program is built: BANK_FORMAT is one of the generated FORMAT_* numbers.
// Bank value j = (plane * wy + iy) * wx + ix covers the window of (wy, wx) samples from offset
// (wy0, wx0); sample (iy, ix) sits at offset ((iy + wy0) * sy, (ix + wx0) * sx) metres.
// Work item w writes the GROUP values j = GROUP w ... GROUP w + GROUP - 1, walking the window
// without a division per value. Indices are 32-bit (the host refuses banks of 2^32 bits or
// more). Needs lens_values.cl.

#define GROUP 32

#if BANK_FORMAT == FORMAT_COMPLEX64
typedef float2 bank_t;
#elif BANK_FORMAT == FORMAT_FLOAT32
typedef float bank_t;
#else
typedef uchar bank_t;
#endif

inline int sample_code(int lens, int bits, float dx, float dy, float z, float inv_lam)
{
    float r2 = dx * dx + dy * dy;
    return lens_code(lens, bits, zone_number(r2, z, inv_lam, sqrt(r2 + z * z)));
}

// The walk over the GROUP values from j0 = GROUP * w: per value, its offsets dx, dy (m) and depth
// z (m), then BODY with lane l; the row/plane wrap is carried along, no division per value.
#define FOR_GROUP(BODY)                                                                        \
    uint j0 = get_global_id(0) * GROUP;                                                        \
    if (j0 >= count)                                                                           \
        return;                                                                                \
    uint plane_size = (uint)(wy * wx);                                                         \
    uint plane = j0 / plane_size, rest = j0 - plane * plane_size;                              \
    int iy = (int)(rest / (uint)wx), ix = (int)(rest - (uint)iy * (uint)wx);                   \
    int n = (int)min((uint)GROUP, count - j0);                                                 \
    float z = zs[plane], dy = (float)(iy + wy0) * sy;                                          \
    for (int l = 0; l < n; ++l) {                                                              \
        float dx = (float)(ix + wx0) * sx;                                                     \
        BODY                                                                                   \
        if (++ix == wx) {                                                                      \
            ix = 0;                                                                            \
            if (++iy == wy) {                                                                  \
                iy = 0;                                                                        \
                z = zs[min((int)++plane, planes - 1)];                                         \
            }                                                                                  \
            dy = (float)(iy + wy0) * sy;                                                       \
        }                                                                                      \
    }

// count: values in the bank; n_bytes: its bytes; code_bits: bits per packed code.
__kernel void write_bank(__global bank_t *bank, uint count, uint n_bytes, int code_bits, int lens,
                         int bits, int wy, int wx, int wy0, int wx0, float sy, float sx, int planes,
                         __global const float *zs, float inv_lam)
{
#if BANK_FORMAT == FORMAT_COMPLEX64
    FOR_GROUP(bank[j0 + l] = lens_value(lens, bits, dx, dy, z, inv_lam);)
#elif BANK_FORMAT == FORMAT_FLOAT32
    FOR_GROUP(bank[j0 + l] = lens_value(lens, bits, dx, dy, z, inv_lam).x;)
#elif BANK_FORMAT == FORMAT_BYTE
    FOR_GROUP(bank[j0 + l] = (uchar)sample_code(lens, bits, dx, dy, z, inv_lam);)
#else
    // Packed: codes in one little-endian bit stream (bit g is bit g % 8 of byte g / 8, code j
    // holds bits j * code_bits onwards), so the GROUP codes of work item w fill the
    // GROUP * code_bits / 8 bytes from w * GROUP * code_bits / 8 (the last byte perhaps in part).
    uint next = get_global_id(0) * (GROUP / 8) * (uint)code_bits;
    uint held = 0;
    int filled = 0;
    FOR_GROUP(held |= (uint)sample_code(lens, bits, dx, dy, z, inv_lam) << filled;
              filled += code_bits;
              if (filled >= 8) {
                  bank[next++] = (uchar)held;
                  held >>= 8;
                  filled -= 8;
              })
    if (filled > 0 && next < n_bytes)
        bank[next] = (uchar)held;
#endif
}
