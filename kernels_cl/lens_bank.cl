// Writing a "spatial" bank: every plane's kernel in the lens's compact storage type.
// Bank value j = (plane * wy + iy) * wx + ix covers the window of (wy, wx) samples centred on
// offset 0; sample (iy, ix) sits at offset ((iy - (wy-1)/2) * sy, (ix - (wx-1)/2) * sx) metres.
// Needs lens_values.cl. The work-item count is rounded up to the work group; extra items return.

inline float2 bank_lens_value(int lens, int bits, ulong j, int wy, int wx, float sy, float sx,
                              __global const float *zs, float inv_lam)
{
    int ix = (int)(j % (ulong)wx);
    int iy = (int)((j / (ulong)wx) % (ulong)wy);
    int plane = (int)(j / ((ulong)wx * (ulong)wy));
    float dx = (float)(ix - (wx - 1) / 2) * sx;
    float dy = (float)(iy - (wy - 1) / 2) * sy;
    return lens_value(lens, bits, dx, dy, zs[plane], inv_lam);
}

inline int bank_lens_code(int lens, int bits, ulong j, int wy, int wx, float sy, float sx,
                          __global const float *zs, float inv_lam)
{
    int ix = (int)(j % (ulong)wx);
    int iy = (int)((j / (ulong)wx) % (ulong)wy);
    int plane = (int)(j / ((ulong)wx * (ulong)wy));
    float dx = (float)(ix - (wx - 1) / 2) * sx;
    float dy = (float)(iy - (wy - 1) / 2) * sy;
    float z = zs[plane];
    float r2 = dx * dx + dy * dy;
    return lens_code(lens, bits, zone_number(r2, z, inv_lam, sqrt(r2 + z * z)));
}

__kernel void write_complex_bank(__global float2 *bank, ulong count, int lens, int bits, int wy,
                                 int wx, float sy, float sx, __global const float *zs, float inv_lam)
{
    ulong j = get_global_id(0);
    if (j < count)
        bank[j] = bank_lens_value(lens, bits, j, wy, wx, sy, sx, zs, inv_lam);
}

__kernel void write_real_bank(__global float *bank, ulong count, int lens, int bits, int wy,
                              int wx, float sy, float sx, __global const float *zs, float inv_lam)
{
    ulong j = get_global_id(0);
    if (j < count)
        bank[j] = bank_lens_value(lens, bits, j, wy, wx, sy, sx, zs, inv_lam).x;
}

// One byte per value: the value itself for fzp/bzp (0/1 or -1/+1), the code for pzp.
__kernel void write_byte_bank(__global char *bank, ulong count, int lens, int bits, int wy, int wx,
                              float sy, float sx, __global const float *zs, float inv_lam)
{
    ulong j = get_global_id(0);
    if (j < count) {
        int code = bank_lens_code(lens, bits, j, wy, wx, sy, sx, zs, inv_lam);
        bank[j] = (char)(lens == LENS_BZP ? 2 * code - 1 : code);
    }
}

// Packed codes of `code_bits` bits (1 for fzp/bzp, b for pzp) in one little-endian bit stream;
// one work item per byte.
__kernel void write_packed_bank(__global uchar *bank, ulong n_bytes, ulong count, int code_bits,
                                int lens, int bits, int wy, int wx, float sy, float sx,
                                __global const float *zs, float inv_lam)
{
    ulong byte = get_global_id(0);
    if (byte >= n_bytes)
        return;
    uint packed = 0;
    ulong last = (ulong)(-1);
    int code = 0;
    for (int k = 0; k < 8; ++k) {
        ulong g = byte * 8 + k;
        ulong j = g / (ulong)code_bits;
        if (j >= count)
            break;
        if (j != last) {
            code = bank_lens_code(lens, bits, j, wy, wx, sy, sx, zs, inv_lam);
            last = j;
        }
        packed |= (uint)((code >> (int)(g % (ulong)code_bits)) & 1) << k;
    }
    bank[byte] = (uchar)packed;
}
