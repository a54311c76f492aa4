// quadrant_sum (quadrant_sum.cl) eight frame samples of a row at a time, as float16 vectors: work
// item i = (b, my, k) sums samples mx = 8k .. 8k + 7. On a frame whose side fx is a multiple of
// 16 the eight fold onto eight neighbouring quadrant samples, in order (8k + 7 <= fx/2) or in
// reverse (8k >= fx/2: qx = fx - mx), so each frequency costs one load of eight quadrant values
// and two of four field spectra. The same sums as quadrant_sum4.cl, in the same order; fx % 16
// == 0. The frame (fy, fx) and the batch are arguments. Macros and pairs of eight-float loads
// and stores, never a float16 passed to or returned from a function: clang warns that such a
// call changes the vector ABI on CPUs without AVX-512 (PoCL's builtins vload16 and vstore16 are
// such calls).
// Kept apart from quadrant_sum4.cl on purpose: one body for both widths (two float8 groups
// per item) measured a third slower in either width on PoCL's CPU device.

// Eight floats from p on, and to p on, element by element: the compiler makes one vector load or
// store of them, where PoCL's builtins vload8 and vstore8 can stay calls (the wheel's PoCL 3.0
// keeps them so: a fifth of this kernel's time went to _cl_vload8). The same values either way.
#define LOAD8(p) ((float8)((p)[0], (p)[1], (p)[2], (p)[3], (p)[4], (p)[5], (p)[6], (p)[7]))
#define STORE8(v, p) \
    do { \
        (p)[0] = (v).s0; (p)[1] = (v).s1; (p)[2] = (v).s2; (p)[3] = (v).s3; \
        (p)[4] = (v).s4; (p)[5] = (v).s5; (p)[6] = (v).s6; (p)[7] = (v).s7; \
    } while (0)

#define SIGNS16 (float16)(-1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1)
// Eight complex numbers A (re, im pairs) times one, W.
#define TIMES8(A, W) ((A) * (float16)((W).x) + (A).s1032547698badcfe * (float16)((W).y) * SIGNS16)
// Eight complex numbers times eight, pair by pair.
#define TIMES_PAIRS8(A, B) \
    ((A) * (B).s0022446688aaccee + (A).s1032547698badcfe * (B).s1133557799bbddff * SIGNS16)

__kernel void quadrant_sum8(__global float2 *acc, __global const float *quadrants,
                            __global const float2 *phat, __global const float2 *carrier,
                            __global const float2 *shift_y, __global const float2 *shift_x,
                            int g, int f0, int n, int p0, int planes, int accumulate,
                            int batch, int fy, int fx)
{
    int i = get_global_id(0);
    int quad_y = fy / 2 + 1, quad_x = fx / 2 + 1;
    if (i >= batch * fy * (fx / 8))
        return;
    int mx = 8 * (i % (fx / 8)), my = (i / (fx / 8)) % fy, b = i / ((fx / 8) * fy);
    int in_order = mx + 7 < quad_x;
    int q = b * (quad_y * quad_x) + (my < quad_y ? my : fy - my) * quad_x
            + (in_order ? mx : fx - mx - 7);
    int m = my * fx + mx;
    int plane = min(p0 + b, planes - 1);
    float16 sum = (float16)(0.0f);
    for (int f = 0; f < n; f++) {
        float8 c = LOAD8(quadrants + f * (batch * quad_y * quad_x) + q);
        c = in_order ? c : c.s76543210;
        __global const float *spectrum =
            (__global const float *)(phat + (g + f) * (fy * fx) + m);
        float16 field = (float16)(LOAD8(spectrum), LOAD8(spectrum + 8));
        float2 w = carrier[(f0 + f) * planes + plane];
        sum += c.s0011223344556677 * TIMES8(field, w);
    }
    float2 sy = shift_y[my];
    __global const float *row = (__global const float *)(shift_x + mx);
    float16 shift = (float16)(LOAD8(row), LOAD8(row + 8));
    shift = TIMES8(shift, sy);
    __global float *out = (__global float *)(acc + b * (fy * fx) + m);
    float16 value = TIMES_PAIRS8(sum, shift);
    if (accumulate)
        value += (float16)(LOAD8(out), LOAD8(out + 8));
    float8 low = value.lo, high = value.hi;
    STORE8(low, out);
    STORE8(high, out + 8);
}
