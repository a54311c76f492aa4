// A real, even lens's fly kernels as one quadrant each (zpnlos_cl/backends/opencl/quadrants.py):
// work item i = (b, qy, qx) of a batch of BATCH planes writes the lens value at offset (qy, qx)
// samples on plane p0 + b (planes past the last repeat it) at n kernel frequencies
// inv_lam[f0 + f] (1/m) to output[f, b, qy, qx]; zero beyond the kernel's reach (RY, RX
// samples). The offset's distance is formed once for all n (the zone number as lens_value has it).
// Needs lens_values.cl and QY, QX (the quadrant: Fy/2 + 1, Fx/2 + 1), RY, RX, SY, SX (metres),
// BATCH, LENS, BITS.

__kernel void lens_quadrant(__global float *output, __global const float *zs,
                            __global const float *inv_lam, int f0, int n, int p0, int planes)
{
    int i = get_global_id(0);
    if (i >= BATCH * QY * QX)
        return;
    int qx = i % QX, qy = (i / QX) % QY, b = i / (QX * QY);
    int inside = qy <= RY && qx <= RX;
    float z = zs[min(p0 + b, planes - 1)];
    float dx = (float)qx * SX, dy = (float)qy * SY;
    float r2 = dx * dx + dy * dy;
    float distance = sqrt(r2 + z * z);
    for (int f = 0; f < n; f++) {
        float zone = zone_number(r2, z, inv_lam[f0 + f], distance);
        output[f * (BATCH * QY * QX) + i] = inside ? zone_value(LENS, BITS, zone, distance).x
                                                   : 0.0f;
    }
}
