// Writing a "spatial" bank: every plane's kernel in the lens's compact storage type.
// Bank value j = (plane * wy + iy) * wx + ix covers the window of (wy, wx) samples centred on
// offset 0; sample (iy, ix) sits at offset ((iy - (wy-1)/2) * sy, (ix - (wx-1)/2) * sx) metres.
// Work item w writes the GROUP values j = GROUP w ... GROUP w + GROUP - 1, walking the window
// without a division per value. Packed codes of b bits then fill whole bytes. Indices are 32-bit (the host refuses banks of 2^32 bits or
// more). Needs lens_values.cl.

#define GROUP 32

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
    float z = zs[plane], dy = (float)(iy - (wy - 1) / 2) * sy;                                 \
    for (int l = 0; l < n; ++l) {                                                              \
        float dx = (float)(ix - (wx - 1) / 2) * sx;                                            \
        BODY                                                                                   \
        if (++ix == wx) {                                                                      \
            ix = 0;                                                                            \
            if (++iy == wy) {                                                                  \
                iy = 0;                                                                        \
                z = zs[min((int)++plane, planes - 1)];                                         \
            }                                                                                  \
            dy = (float)(iy - (wy - 1) / 2) * sy;                                              \
        }                                                                                      \
    }

#define BANK_ARGS uint count, int lens, int bits, int wy, int wx, float sy, float sx, int planes, \
                  __global const float *zs, float inv_lam

__kernel void write_complex_bank(__global float2 *bank, BANK_ARGS)
{
    FOR_GROUP(bank[j0 + l] = lens_value(lens, bits, dx, dy, z, inv_lam);)
}

__kernel void write_real_bank(__global float *bank, BANK_ARGS)
{
    FOR_GROUP(bank[j0 + l] = lens_value(lens, bits, dx, dy, z, inv_lam).x;)
}

// One byte per value: the value itself for fzp/bzp (0/1 or -1/+1), the code for pzp.
__kernel void write_byte_bank(__global char *bank, BANK_ARGS)
{
    FOR_GROUP(int code = sample_code(lens, bits, dx, dy, z, inv_lam);
              bank[j0 + l] = (char)(lens == LENS_BZP ? 2 * code - 1 : code);)
}

// Codes of `code_bits` bits (1 for fzp/bzp, b for pzp) in one little-endian bit stream: bit g
// is bit g % 8 of byte g / 8 and code j holds bits j * code_bits onwards, so the GROUP codes of
// work item w fill the GROUP * code_bits / 8 bytes from w * GROUP * code_bits / 8 (the bank's
// last byte perhaps in part).
__kernel void write_packed_bank(__global uchar *bank, uint n_bytes, int code_bits, BANK_ARGS)
{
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
}
