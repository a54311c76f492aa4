// A confocal pulse's spectral sum from real, even kernels' quadrant spectra
// (zpnlos_cl/backends/opencl/quadrants.py): frame sample i = (b, my, mx) of a batch of `batch`
// planes gets, over n frequencies from f0 (held from place g of the group `phat`),
//     e^{-i theta} sum_f carrier[f0 + f, p0 + b] phat[g + f, my, mx] Q[f, b, qy, qx],
// Q the kernel's DCT-I (the spectrum of its even extension, real), (qy, qx) the fold of
// (my, mx) onto the quadrant, e^{-i theta} = shift_y[my] shift_x[mx] the kernel's place in its
// frame (centred at CY, CX); added to `acc` when `accumulate`, else written over it: one read
// and write of the sum for n frequencies. The frame (fy, fx) and the batch are arguments.

inline float2 times(float2 a, float2 b)
{
    return (float2)(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

// Frame sample (my, mx) of an fy by fx frame folded onto the quadrant (fy/2 + 1 by fx/2 + 1): its
// index within plane b's quadrant.
inline int folded(int b, int my, int mx, int fy, int fx)
{
    int quad_y = fy / 2 + 1, quad_x = fx / 2 + 1;
    return b * (quad_y * quad_x) + (my < quad_y ? my : fy - my) * quad_x
           + (mx < quad_x ? mx : fx - mx);
}

// e^{-i theta} of frame sample (my, mx): the kernel's place in its frame.
inline float2 frame_shift(__global const float2 *shift_y, __global const float2 *shift_x,
                          int my, int mx)
{
    return times(shift_y[my], shift_x[mx]);
}

__kernel void quadrant_sum(__global float2 *acc, __global const float *quadrants,
                           __global const float2 *phat, __global const float2 *carrier,
                           __global const float2 *shift_y, __global const float2 *shift_x,
                           int g, int f0, int n, int p0, int planes, int accumulate,
                           int batch, int fy, int fx)
{
    int i = get_global_id(0);
    if (i >= batch * fy * fx)
        return;
    int mx = i % fx, my = (i / fx) % fy, b = i / (fx * fy);
    int q = folded(b, my, mx, fy, fx), quadrant = (fy / 2 + 1) * (fx / 2 + 1);
    int plane = min(p0 + b, planes - 1);
    float2 sum = (float2)(0.0f, 0.0f);
    for (int f = 0; f < n; f++) {
        float2 field = phat[(g + f) * (fy * fx) + my * fx + mx];
        float2 weight = carrier[(f0 + f) * planes + plane];
        sum += quadrants[f * (batch * quadrant) + q] * times(field, weight);
    }
    float2 value = times(sum, frame_shift(shift_y, shift_x, my, mx));
    if (accumulate)
        value += acc[i];
    acc[i] = value;
}
