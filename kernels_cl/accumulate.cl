// A coherent sum of frequencies (a pulse, several lasers) over the inverse FFT's frames, into a
// batch of the voxels' shape (its magnitude is plane_magnitude.cl's, or NumPy's on the host's
// CPU: zpnlos_cl/backends/opencl/magnitude.py). The voxel (y, x) of a plane is frame sample
// (y + oy, x + ox). Frame [b, fy, fx] complex (x real, y imaginary).

// Coherent sum (virtual pulse, several lasers): acc[b] += carrier[b] * exp(2 pi i f e) * Phi_f,
// where carrier[f, p] = W(f) exp(2 pi i f 2 z_p) holds the weight, the plane carrier and the z
// part of the illumination path d_l = |x_l - x_v| = z + e, and e = rho^2 / (d_l + z) is what is
// left of it per voxel: excess[laser, b, y, x] (metres, host, double; the same for every
// frequency). Confocal (illuminate = 0): carrier[f, p] is the plane carrier exp(2 pi i (2f) z_p)
// of the kernel at 2f and there is no illumination term. Work item r = b * ny + y does row y of
// plane b (no division per voxel).
__kernel void accumulate_frequency(__global float2 *acc, __global const float2 *frame,
                                   __global const float2 *carrier, __global const float *excess,
                                   int laser, int f_index, int p0, int planes, float freq,
                                   int illuminate, int batch, int ny, int nx, int fy, int fx,
                                   int oy, int ox)
{
    int r = get_global_id(0);
    if (r >= batch * ny)
        return;
    int y = r % ny, b = r / ny;
    float2 c = carrier[(size_t)f_index * planes + min(p0 + b, planes - 1)];
    __global float2 *row = acc + (size_t)r * nx;
    __global const float *path = excess + ((size_t)laser * batch * ny + r) * nx;
    __global const float2 *values = frame + ((size_t)b * fy + y + oy) * fx + ox;
    for (int x = 0; x < nx; ++x) {
        float2 e = c;
        if (illuminate) {
            float t = freq * path[x];
            float turns = 2.0f * (t - floor(t));
            float cs = cospi(turns), sn = sinpi(turns);
            e = (float2)(c.x * cs - c.y * sn, c.x * sn + c.y * cs);
        }
        float2 v = values[x];
        row[x] += (float2)(e.x * v.x - e.y * v.y, e.x * v.y + e.y * v.x);
    }
}
