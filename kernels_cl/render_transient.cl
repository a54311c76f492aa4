// Three-bounce transient of Lambertian surface samples lit from one laser point on the wall.
// Work item g gathers, for its 8 wall points s = 8g ... 8g + 7 (flattened y * nx + x, padded to
// n_pad), every sample of [first, first + count) into those points' own histogram columns
// hist[bin * n_pad + s] ([t, y, x] layout): no two work items write the same address, so no
// atomics are needed.
// sample[i] = (x, y, z, d_l): position (m) and laser-side path |x_l - p| (m).
// normal[i] = (nx, ny, nz, g): unit normal and the laser-side factor
//             g = albedo * area * cos(wall at x_l) * cos(surface to x_l) / d_l^2 (host, double).
// Weight at wall point x_s: g * cos(surface to x_s) * cos(wall at x_s) / d_s^2, bin
// round((d_l + d_s - t_start) / delta_t); samples facing away from x_s are culled.
// Confocal (confocal = 1: the laser at x_s): d_l = 0 and g = albedo * area on the host; the path is
// 2 d_s and the weight g * (cos(surface to x_s) * cos(wall at x_s) / d_s^2)^2.
__kernel void render_transient(__global float *hist, __global const float4 *sample,
                               __global const float4 *normal, __global const float *wall_x,
                               __global const float *wall_y, int first, int count, int n_pad,
                               float t_start, float inv_dt, int n_bins, int confocal)
{
    int gid = get_global_id(0);
    if (gid * 8 >= n_pad)
        return;
    float8 wx = vload8(gid, wall_x), wy = vload8(gid, wall_y);
    __global float *column = hist + gid * 8;
    int bins[8];
    float weights[8];
    for (int i = first; i < first + count; ++i) {
        float4 p = sample[i], n = normal[i];
        float8 vx = wx - p.x, vy = wy - p.y;  // sample -> wall point; its z part is -p.z
        float8 d2 = vx * vx + vy * vy + p.z * p.z;
        float8 facing = n.x * vx + n.y * vy - n.z * p.z;  // d_s * cos(surface to x_s)
        float8 d_s = sqrt(d2);
        float8 b = floor(((confocal ? d_s : (float8)p.w) + d_s - t_start) * inv_dt + 0.5f);
        int8 inside = facing > 0.0f && b >= 0.0f && b < (float)n_bins;
        vstore8(select((int8)0, convert_int8(b), inside), 0, bins);
        // (facing / d_s) * (p.z / d_s) / d_s^2, twice when confocal
        float8 sensor = facing * p.z / (d2 * d2);
        float8 w = n.w * sensor * (confocal ? sensor : (float8)1.0f);
        vstore8(select((float8)0.0f, w, inside), 0, weights);
        for (int l = 0; l < 8; ++l)
            column[(size_t)bins[l] * n_pad + l] += weights[l];
    }
}
