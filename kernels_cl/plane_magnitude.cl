// From the inverse FFT's frame to the volume: I = |Phi| (one frequency, or a sum made in the
// spectra). The voxel (y, x) of a plane is frame sample (y + oy, x + ox). Planes b of a batch are
// volume planes p0 + b; only `valid` planes are kept. Volume [z, y, x] float32; frame
// [b, fy, fx] complex (x real, y imaginary).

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
