// The "asm" storage's inverse-FFT input for a batch of planes: the RSD transfer function of
// each plane (zpnlos_cl/physics/lenses.py, rsd_transfer) times the field spectrum, summed over
// a group of n fields (zpnlos_cl/physics/pulse_sum.py derives both the sum and the stepping):
//
//   out[b, m] (+)= sum_k carrier[f0 + k, p0 + b] * T_{f0 + k}(z_{p0 + b}, m) * phat[fg + k, m]
//
// (carrier only when use_carrier: a confocal pulse's spectral sum; else n = 1, no carrier). At
// frame sample m, spatial frequency q = (qx, qy) with f2 = |q|^2 (frame[m] = (qx, qy, f2, 0),
// formed on the host in float32 as rsd_band forms them): T = A(q) exp(-2 pi i z r),
// r = f2 / (s + k), s = sqrt(k^2 - f2), k = 1/lambda = inv_lam[f], A = (1 / s) centre[m] with
// centre[m] = (i / (SY SX)) exp(-2 pi i (my CY / FY + mx CX / FX)) (host, double); zero where
// s^2 <= 0 or outside the band -REACH_X0 s <= qx z <= REACH_X1 s (and so for y), formed as
// rsd_band forms it. stepped = 1 (planes dz apart): T(z + dz) = T(z) exp(-2 pi i dz r), one
// complex multiplication per plane, evaluated directly every ANCHOR planes; stepped = 0: every
// plane directly. Defines: FY, FX, REACH_Y0, REACH_Y1, REACH_X0, REACH_X1 (metres, float
// literals), ANCHOR. out [count, FY, FX]; phat [., FY, FX]; carrier [F, planes]; planes past
// the last repeat it.

// No fused multiply-adds: the band limit is decided with the float32 operations of the NumPy
// reference (lenses.rsd_band), so both keep the same frequencies.
#pragma OPENCL FP_CONTRACT OFF

inline float2 cmul(float2 a, float2 b)
{
    return (float2)(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

// exp(-2 pi i turns), the whole turns dropped first (as rsd_transfer in float32)
inline float2 unit_phase(float turns)
{
    turns -= floor(turns);
    return (float2)(cospi(2.0f * turns), -sinpi(2.0f * turns));
}

__kernel void asm_sum(__global float2 *out, __global const float2 *phat,
                      __global const float4 *frame, __global const float2 *centre,
                      __global const float *inv_lam, __global const float2 *carrier,
                      __global const float *zs, int f0, int fg, int n, int p0, int count,
                      int planes, float dz, int stepped, int use_carrier, int accumulate)
{
    int m = get_global_id(0);
    if (m >= FY * FX)
        return;
    float4 q = frame[m];  // (qx, qy, f2, 0)
    float2 acc[ANCHOR];
    for (int c0 = 0; c0 < count; c0 += ANCHOR) {
        int len = min(ANCHOR, count - c0);
        int step_planes = stepped && len > 2;  // else each plane directly (as cheap for two)
        for (int b = 0; b < len; ++b)
            acc[b] = (float2)(0.0f, 0.0f);
        for (int k = 0; k < n; ++k) {
            float lam = inv_lam[f0 + k];
            float s2 = lam * lam - q.z;
            if (!(s2 > 0.0f))  // evanescent
                continue;
            float s = sqrt(s2);
            float rate = q.z / (s + lam);
            float2 p = phat[(size_t)(fg + k) * FY * FX + m] * (1.0f / s);
            float2 step = step_planes ? unit_phase(dz * rate) : (float2)(1.0f, 0.0f);
            float2 t = (float2)(1.0f, 0.0f);
            for (int b = 0; b < len; ++b) {
                int plane = min(p0 + c0 + b, planes - 1);
                float z = zs[plane];
                t = (b > 0 && step_planes) ? cmul(t, step) : unit_phase(z * rate);
                float ox = q.x * z, oy = q.y * z;  // the stationary offset times s
                if (ox < -REACH_X0 * s || ox > REACH_X1 * s || oy < -REACH_Y0 * s
                    || oy > REACH_Y1 * s)
                    continue;
                float2 v = cmul(t, p);
                acc[b] += use_carrier ? cmul(v, carrier[(size_t)(f0 + k) * planes + plane]) : v;
            }
        }
        float2 c = centre[m];
        for (int b = 0; b < len; ++b) {
            size_t at = (size_t)(c0 + b) * FY * FX + m;
            float2 v = cmul(acc[b], c);
            out[at] = accumulate ? out[at] + v : v;
        }
    }
}
