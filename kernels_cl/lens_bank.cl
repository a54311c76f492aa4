// Writing a "spatial" bank: every plane's kernel in the lens's compact storage type.
// Bank value j = (plane * wy + iy) * wx + ix covers the window of (wy, wx) samples centred on
// offset 0; sample (iy, ix) sits at offset ((iy - (wy-1)/2) * sy, (ix - (wx-1)/2) * sx) metres.
// Needs lens_values.cl. Indices are 32-bit (the host refuses banks of 2^32 bits or more). The
// work-item count is rounded up to the work group; extra items return.

inline float2 window_offset(int iy, int ix, int wy, int wx, float sy, float sx)
{
    return (float2)((float)(ix - (wx - 1) / 2) * sx, (float)(iy - (wy - 1) / 2) * sy);
}

inline float2 bank_value(int lens, int bits, uint j, int wy, int wx, float sy, float sx,
                         __global const float *zs, float inv_lam)
{
    uint plane_size = (uint)(wy * wx);
    uint plane = j / plane_size, rest = j - plane * plane_size;
    int iy = (int)(rest / (uint)wx), ix = (int)(rest - (uint)iy * (uint)wx);
    float2 d = window_offset(iy, ix, wy, wx, sy, sx);
    return lens_value(lens, bits, d.x, d.y, zs[plane], inv_lam);
}

inline int sample_code(int lens, int bits, int iy, int ix, float z, int wy, int wx, float sy,
                       float sx, float inv_lam)
{
    float2 d = window_offset(iy, ix, wy, wx, sy, sx);
    float r2 = d.x * d.x + d.y * d.y;
    return lens_code(lens, bits, zone_number(r2, z, inv_lam, sqrt(r2 + z * z)));
}

__kernel void write_complex_bank(__global float2 *bank, uint count, int lens, int bits, int wy,
                                 int wx, float sy, float sx, __global const float *zs, float inv_lam)
{
    uint j = get_global_id(0);
    if (j < count)
        bank[j] = bank_value(lens, bits, j, wy, wx, sy, sx, zs, inv_lam);
}

__kernel void write_real_bank(__global float *bank, uint count, int lens, int bits, int wy,
                              int wx, float sy, float sx, __global const float *zs, float inv_lam)
{
    uint j = get_global_id(0);
    if (j < count)
        bank[j] = bank_value(lens, bits, j, wy, wx, sy, sx, zs, inv_lam).x;
}

// One byte per value: the value itself for fzp/bzp (0/1 or -1/+1), the code for pzp.
__kernel void write_byte_bank(__global char *bank, uint count, int lens, int bits, int wy, int wx,
                              float sy, float sx, __global const float *zs, float inv_lam)
{
    uint j = get_global_id(0);
    if (j >= count)
        return;
    uint plane_size = (uint)(wy * wx);
    uint plane = j / plane_size, rest = j - plane * plane_size;
    int iy = (int)(rest / (uint)wx), ix = (int)(rest - (uint)iy * (uint)wx);
    int code = sample_code(lens, bits, iy, ix, zs[plane], wy, wx, sy, sx, inv_lam);
    bank[j] = (char)(lens == LENS_BZP ? 2 * code - 1 : code);
}

// Codes of `code_bits` bits (1 for fzp/bzp, b for pzp) packed in one little-endian bit stream:
// bit g of the stream is bit g % 8 of byte g / 8, and code j holds bits j*code_bits onwards.
// One work item per byte; it walks the (few) consecutive samples whose bits the byte holds.
__kernel void write_packed_bank(__global uchar *bank, uint n_bytes, uint count, int code_bits,
                                int lens, int bits, int wy, int wx, float sy, float sx,
                                __global const float *zs, float inv_lam)
{
    uint byte = get_global_id(0);
    if (byte >= n_bytes)
        return;
    uint first_bit = byte * 8u;
    uint j = first_bit / (uint)code_bits;
    int shift = (int)(first_bit - j * (uint)code_bits);
    uint plane_size = (uint)(wy * wx);
    uint plane = j / plane_size, rest = j - plane * plane_size;
    int iy = (int)(rest / (uint)wx), ix = (int)(rest - (uint)iy * (uint)wx);
    uint packed = 0;
    int k = 0;
    while (k < 8 && j < count) {
        int code = sample_code(lens, bits, iy, ix, zs[plane], wy, wx, sy, sx, inv_lam);
        for (; shift < code_bits && k < 8; ++shift, ++k)
            packed |= (uint)((code >> shift) & 1) << k;
        shift = 0;
        ++j;
        if (++ix == wx) {
            ix = 0;
            if (++iy == wy) {
                iy = 0;
                ++plane;
            }
        }
    }
    bank[byte] = (uchar)packed;
}
