// A confocal pulse's spectral sum from real, even kernels' quadrant spectra
// (zpnlos_cl/backends/opencl/quadrants.py): frame sample i = (b, my, mx) of a batch of `batch`
// planes gets, over n frequencies from f0 (held from place g of the group `phat`),
//     e^{-i theta} sum_f carrier[f0 + f, p0 + b] phat[g + f, my, mx] Q[f, b, qy, qx],
// Q the kernel's DCT-I (the spectrum of its even extension, real), (qy, qx) the fold of
// (my, mx) onto the quadrant, e^{-i theta} = shift_y[my] shift_x[mx] the kernel's place in its
// frame (centred at CY, CX); added to `acc` when `accumulate`, else written over it: one read
// and write of the sum for n frequencies. Needs FY, FX, QY, QX (the batch an argument).

inline float2 times(float2 a, float2 b)
{
    return (float2)(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

// Frame sample (my, mx) folded onto the quadrant: its index within plane b's quadrant.
inline int folded(int b, int my, int mx)
{
    return b * (QY * QX) + (my < QY ? my : FY - my) * QX + (mx < QX ? mx : FX - mx);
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
                           int batch)
{
    int i = get_global_id(0);
    if (i >= batch * FY * FX)
        return;
    int mx = i % FX, my = (i / FX) % FY, b = i / (FX * FY);
    int q = folded(b, my, mx);
    int plane = min(p0 + b, planes - 1);
    float2 sum = (float2)(0.0f, 0.0f);
    for (int f = 0; f < n; f++) {
        float2 field = phat[(g + f) * (FY * FX) + my * FX + mx];
        float2 weight = carrier[(f0 + f) * planes + plane];
        sum += quadrants[f * (batch * QY * QX) + q] * times(field, weight);
    }
    float2 value = times(sum, frame_shift(shift_y, shift_x, my, mx));
    if (accumulate)
        value += acc[i];
    acc[i] = value;
}
