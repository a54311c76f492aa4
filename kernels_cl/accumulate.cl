// From the inverse FFT's frame to the volume. The voxel (y, x) of a plane is frame sample
// (y + oy, x + ox). Planes b of a batch are volume planes p0 + b; only `valid` planes are kept.
// Volume [z, y, x] float32; frame [b, fy, fx] complex (x real, y imaginary).

// Single frequency: I = |Phi|.
__kernel void plane_magnitude(__global float *volume, __global const float2 *frame, int p0,
                              int valid, int ny, int nx, int fy, int fx, int oy, int ox)
{
    int gid = get_global_id(0);
    if (gid >= valid * ny * nx)
        return;
    int x = gid % nx, y = (gid / nx) % ny, b = gid / (nx * ny);
    float2 v = frame[((size_t)b * fy + y + oy) * fx + x + ox];
    volume[(size_t)(p0 + b) * ny * nx + (size_t)y * nx + x] = hypot(v.x, v.y);
}

// Coherent sum (virtual pulse, several lasers): acc[b] += carrier[b] * exp(2 pi i f rho^2 / (d_l + z))
// * Phi_f, where carrier[f, p] = W(f) exp(2 pi i f 2 z_p) holds the weight, the plane carrier and the
// z part of the illumination path d_l = |x_l - x_v| = z + rho^2 / (d_l + z) (computed on the host in
// double). Confocal (illuminate = 0): carrier[f, p] is the plane carrier exp(2 pi i (2f) z_p) of the
// kernel at 2f and there is no illumination term.
__kernel void accumulate_frequency(__global float2 *acc, __global const float2 *frame,
                                   __global const float2 *carrier, __global const float *zs,
                                   int f_index, int p0, int planes, float freq, float rel_x0, float rel_y0,
                                   float sx, float sy, int illuminate, int batch, int ny, int nx,
                                   int fy, int fx, int oy, int ox)
{
    int gid = get_global_id(0);
    if (gid >= batch * ny * nx)
        return;
    int x = gid % nx, y = (gid / nx) % ny, b = gid / (nx * ny);
    int plane = min(p0 + b, planes - 1);
    float z = zs[plane];
    float rx = rel_x0 + x * sx, ry = rel_y0 + y * sy;
    float rho2 = rx * rx + ry * ry;
    float whole;
    float turns = illuminate ? 2.0f * fract(freq * rho2 / (sqrt(rho2 + z * z) + z), &whole) : 0.0f;
    float2 c = carrier[(size_t)f_index * planes + plane];
    float2 e = (float2)(c.x * cospi(turns) - c.y * sinpi(turns), c.x * sinpi(turns) + c.y * cospi(turns));
    float2 v = frame[((size_t)b * fy + y + oy) * fx + x + ox];
    acc[gid] += (float2)(e.x * v.x - e.y * v.y, e.x * v.y + e.y * v.x);
}

__kernel void batch_magnitude(__global float *volume, __global const float2 *acc, int p0,
                              int valid, int ny, int nx)
{
    int gid = get_global_id(0);
    if (gid >= valid * ny * nx)
        return;
    float2 v = acc[gid];
    volume[(size_t)p0 * ny * nx + gid] = hypot(v.x, v.y);
}
