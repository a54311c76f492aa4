// A real, even lens's fly kernels as one quadrant each (zpnlos_cl/backends/opencl/quadrants.py):
// work item i = (b, qy, g) of a batch of `batch` planes writes the lens values at offsets
// (qy, 8g .. 8g + 7) samples (those below QX) on plane p0 + b (planes past the last repeat it)
// at n kernel frequencies inv_lam[f0 + f] (1/m) to output[f, b, qy, qx]; zero beyond the
// kernel's reach (ry, rx samples), the samples sy, sx metres apart. The offsets' distances are
// formed once for all n, eight lanes as one float8 (ZONE_NUMBER and real_zone_value8 of
// lens_values.cl): an item looping over frequencies one sample at a time ran scalar on PoCL.
// Needs lens_values.cl and QY, QX (the quadrant: Fy/2 + 1, Fx/2 + 1), LENS; the lattice and the
// batch are arguments, so one program serves every capture of a frame shape.

#define GROUPS ((QX + 7) / 8)  // eight-sample groups of a quadrant row, the last one partial

__kernel void lens_quadrant(__global float *output, __global const float *zs,
                            __global const float *inv_lam, int f0, int n, int p0, int planes,
                            int batch, float sy, float sx, int ry, int rx)
{
    int i = get_global_id(0);
    if (i >= batch * QY * GROUPS)
        return;
    int qx = 8 * (i % GROUPS), qy = (i / GROUPS) % QY, b = i / (GROUPS * QY);
    float z = zs[min(p0 + b, planes - 1)];
    int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7) + qx;
    float8 dx = convert_float8(lane) * sx;
    float dy = (float)qy * sy;
    float8 r2 = dx * dx + dy * dy;
    float8 distance = sqrt(r2 + z * z);
    float8 denominator = ZONE_DENOMINATOR(distance, z);
    int8 inside = (lane <= rx) & (qy <= ry ? (int8)(-1) : (int8)(0));
    __global float *row = output + b * (QY * QX) + qy * QX + qx;
    for (int f = 0; f < n; f++) {
        float8 zone = ZONE_NUMBER(r2, inv_lam[f0 + f], denominator);
        float8 value = select((float8)(0.0f), real_zone_value8(LENS, zone), inside);
        __global float *out = row + f * (batch * QY * QX);
        if (qx + 7 < QX) {
            vstore8(value, 0, out);
        } else {  // the row's last, partial group
            float lanes[8];
            vstore8(value, 0, lanes);
            for (int k = 0; k < QX - qx; k++)
                out[k] = lanes[k];
        }
    }
}
