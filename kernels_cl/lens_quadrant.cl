// A real, even lens's fly kernels as one quadrant each (zpnlos_cl/backends/opencl/quadrants.py):
// work item i = (b, qy, g) of a batch of `batch` planes writes the lens values at offsets
// (qy, 8g .. 8g + 7) samples (those inside the quadrant) on plane p0 + b (planes past the last
// repeat it) at n kernel frequencies inv_lam[f0 + f] (1/m) to output[f, b, qy, qx]; zero beyond the
// kernel's reach (ry, rx samples), the samples sy, sx metres apart. The offsets' distances are
// formed once for all n, eight lanes as one float8 (ZONE_NUMBER and real_zone_value8 of
// lens_values.cl): an item looping over frequencies one sample at a time ran scalar on PoCL.
// Needs lens_values.cl. The lens (its number), the frame (fy, fx: the quadrant is fy/2 + 1 by
// fx/2 + 1), the lattice and the batch are arguments, so one program serves every capture and
// every real lens (zpnlos_cl/backends/opencl/base_program.py).

__kernel void lens_quadrant(__global float *output, __global const float *zs,
                            __global const float *inv_lam, int f0, int n, int p0, int planes,
                            int batch, float sy, float sx, int ry, int rx, int lens, int fy,
                            int fx)
{
    int i = get_global_id(0);
    int quad_y = fy / 2 + 1, quad_x = fx / 2 + 1;
    int groups = (quad_x + 7) / 8;  // eight-sample groups of a quadrant row, the last one partial
    if (i >= batch * quad_y * groups)
        return;
    int qx = 8 * (i % groups), qy = (i / groups) % quad_y, b = i / (groups * quad_y);
    float z = zs[min(p0 + b, planes - 1)];
    int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7) + qx;
    float8 dx = convert_float8(lane) * sx;
    float dy = (float)qy * sy;
    float8 r2 = dx * dx + dy * dy;
    float8 distance = sqrt(r2 + z * z);
    float8 denominator = ZONE_DENOMINATOR(distance, z);
    int8 inside = (lane <= rx) & (qy <= ry ? (int8)(-1) : (int8)(0));
    __global float *row = output + b * (quad_y * quad_x) + qy * quad_x + qx;
    for (int f = 0; f < n; f++) {
        float8 zone = ZONE_NUMBER(r2, inv_lam[f0 + f], denominator);
        float8 value = select((float8)(0.0f), real_zone_value8(lens, zone), inside);
        __global float *out = row + f * (batch * quad_y * quad_x);
        if (qx + 7 < quad_x) {
            vstore8(value, 0, out);
        } else {  // the row's last, partial group
            float lanes[8];
            vstore8(value, 0, lanes);
            for (int k = 0; k < quad_x - qx; k++)
                out[k] = lanes[k];
        }
    }
}
