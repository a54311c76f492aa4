// A fly kernel (RSD, trimmed RSD) stepped from kernel frequency to kernel frequency
// (zpnlos_cl/physics/pulse_sum.py derives it): frame sample i = (b, iy, ix) of a batch of kernel
// frames, plane p0 + b (planes past the last repeat it), offset (iy - CY, ix - CX) samples; zero
// outside the kernel lattice (KY, KX) and the lens window (WY, WX samples from WY0, WX0).
// Needs lens_values.cl and FY, FX, KY, KX, CY, CX, WY0, WY, WX0, WX, SY, SX (metres), LENS.

inline int inside_kernel(int iy, int ix)
{
    int oy = iy - CY, ox = ix - CX;
    return iy < KY && ix < KX && oy >= WY0 && oy < WY0 + WY && ox >= WX0 && ox < WX0 + WX;
}

// The anchor: the kernel at inv_lam (1/m) evaluated directly into output and state, and (with
// with_step: the batch's first) the step factor exp(i pi M_step), M_step the zone number at
// step_inv_lam (the frequencies' step).
__kernel void lens_anchor(__global float2 *output, __global float2 *state, __global float2 *step,
                          __global const float *zs, int p0, int planes, int n, float inv_lam,
                          float step_inv_lam, int with_step)
{
    int i = get_global_id(0);
    if (i >= n)
        return;
    int ix = i % FX, iy = (i / FX) % FY, b = i / (FX * FY);
    float2 value = (float2)(0.0f, 0.0f), factor = (float2)(1.0f, 0.0f);
    if (inside_kernel(iy, ix)) {
        float z = zs[min(p0 + b, planes - 1)];
        float dx = (float)(ix - CX) * SX, dy = (float)(iy - CY) * SY;
        value = lens_value(LENS, 1, dx, dy, z, inv_lam);
        if (with_step) {
            float r2 = dx * dx + dy * dy;
            float zone = zone_number(r2, z, step_inv_lam, sqrt(r2 + z * z));
            factor = (float2)(cospi(zone), sinpi(zone));
        }
    }
    output[i] = value;
    state[i] = value;
    if (with_step)
        step[i] = factor;
}

// The next frequency: state times its step factor, into state and output.
__kernel void lens_step(__global float2 *output, __global float2 *state,
                        __global const float2 *step, int n)
{
    int i = get_global_id(0);
    if (i >= n)
        return;
    float2 a = state[i], s = step[i];
    float2 value = (float2)(a.x * s.x - a.y * s.y, a.x * s.y + a.y * s.x);
    state[i] = value;
    output[i] = value;
}
