// One frequency's spectra from real, even kernels' quadrant spectra
// (zpnlos_cl/backends/opencl/quadrants.py): frame sample i = (b, my, mx) of a batch of `batch`
// planes is e^{-i theta} Q[b, qy, qx] phat[g, my, mx], Q the kernel's DCT-I, (qy, qx) the fold of
// (my, mx) onto the quadrant, e^{-i theta} = shift_y[my] shift_x[mx] the kernel's place in its
// frame: what the inverse FFT of a plane takes. The frame (fy, fx) and the batch are arguments.
// Needs times(), folded(), frame_shift() (quadrant_sum.cl).

__kernel void quadrant_product(__global float2 *spectra, __global const float *quadrants,
                               __global const float2 *phat, __global const float2 *shift_y,
                               __global const float2 *shift_x, int g, int batch, int fy,
                               int fx)
{
    int i = get_global_id(0);
    if (i >= batch * fy * fx)
        return;
    int mx = i % fx, my = (i / fx) % fy, b = i / (fx * fy);
    float2 field = phat[g * (fy * fx) + my * fx + mx];
    float2 shift = frame_shift(shift_y, shift_x, my, mx);
    spectra[i] = quadrants[folded(b, my, mx, fy, fx)] * times(field, shift);
}
