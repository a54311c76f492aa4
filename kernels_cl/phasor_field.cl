// The phasor field: a DFT of the histograms at the requested frequencies.
// P[f, s] += sum_k H[k0 + k, s] * table[f, k0 + k] over a chunk of `chunk` bins starting at k0,
// with table[f, k] = exp(-2 pi i f t_k) computed on the host in double precision. Work item
// (f, s); H is [k, s] for s = y * nx + x, so neighbouring items read neighbouring floats.
__kernel void accumulate_phasor(__global float2 *field, __global const float *h,
                                __global const float2 *table, int k0, int chunk, int n_bins,
                                int n_sensors, int n_freqs)
{
    int gid = get_global_id(0);
    if (gid >= n_freqs * n_sensors)
        return;
    int s = gid % n_sensors, f = gid / n_sensors;
    float2 sum = (float2)(0.0f, 0.0f);
    for (int k = 0; k < chunk; ++k) {
        float value = h[(size_t)k * n_sensors + s];
        float2 w = table[(size_t)f * n_bins + k0 + k];
        sum += value * w;
    }
    field[gid] += sum;
}

// Removing the device paths inside t: P[f, s] *= exp(+2 pi i f d_s), shift[f, s] from the host.
__kernel void apply_sensor_phase(__global float2 *field, __global const float2 *shift, int count)
{
    int gid = get_global_id(0);
    if (gid >= count)
        return;
    float2 a = field[gid], b = shift[gid];
    field[gid] = (float2)(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}
