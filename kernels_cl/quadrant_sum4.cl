// quadrant_sum (quadrant_sum.cl) four frame samples of a row at a time, as float8 vectors: work
// item i = (b, my, k) sums samples mx = 4k .. 4k + 3. On a frame whose side fx is a multiple of
// 8 the four fold onto four neighbouring quadrant samples, in order (4k + 3 <= fx/2) or in
// reverse (4k >= fx/2: qx = fx - mx), so each frequency costs one load of four quadrant values
// and one of four field spectra. The same sum in another float32 rounding; fx % 8 == 0.
// The frame (fy, fx) and the batch are arguments.

// Four complex numbers (re, im pairs) times one.
inline float8 times4(float8 a, float2 w)
{
    return a * (float8)(w.x)
           + a.s10325476 * (float8)(-w.y, w.y, -w.y, w.y, -w.y, w.y, -w.y, w.y);
}

// Four complex numbers times four, pair by pair.
inline float8 times_pairs(float8 a, float8 b)
{
    return a * b.s00224466 + a.s10325476 * b.s11335577 * (float8)(-1, 1, -1, 1, -1, 1, -1, 1);
}

__kernel void quadrant_sum4(__global float2 *acc, __global const float *quadrants,
                            __global const float2 *phat, __global const float2 *carrier,
                            __global const float2 *shift_y, __global const float2 *shift_x,
                            int g, int f0, int n, int p0, int planes, int accumulate,
                            int batch, int fy, int fx)
{
    int i = get_global_id(0);
    int quad_y = fy / 2 + 1, quad_x = fx / 2 + 1;
    if (i >= batch * fy * (fx / 4))
        return;
    int mx = 4 * (i % (fx / 4)), my = (i / (fx / 4)) % fy, b = i / ((fx / 4) * fy);
    int in_order = mx + 3 < quad_x;
    int q = b * (quad_y * quad_x) + (my < quad_y ? my : fy - my) * quad_x
            + (in_order ? mx : fx - mx - 3);
    int m = my * fx + mx;
    int plane = min(p0 + b, planes - 1);
    float8 sum = (float8)(0.0f);
    for (int f = 0; f < n; f++) {
        float4 c = vload4(0, quadrants + f * (batch * quad_y * quad_x) + q);
        c = in_order ? c : c.wzyx;
        float8 field = vload8(0, (__global const float *)(phat + (g + f) * (fy * fx) + m));
        sum += (float8)(c.x, c.x, c.y, c.y, c.z, c.z, c.w, c.w)
               * times4(field, carrier[(f0 + f) * planes + plane]);
    }
    float8 shift = times4(vload8(0, (__global const float *)(shift_x + mx)), shift_y[my]);
    __global float *out = (__global float *)(acc + b * (fy * fx) + m);
    float8 value = times_pairs(sum, shift);
    if (accumulate)
        value += vload8(0, out);
    vstore8(value, 0, out);
}
