## Reikna transformation (input of the inverse FFT), "asm" storage: the RSD transfer function of
## plane (p0 + b) at 1/lambda = inv_lam (rsd_transfer in lens_values.cl, generated here: no kernel
## and no forward FFT) times the field spectrum held at place fg of the group `phat`.
// lens values: ${lens_values}
int plane = min(${p0} + (int)${idxs[0]}, ${planes - 1});
float2 a = rsd_transfer((int)${idxs[1]}, (int)${idxs[2]}, ${fy}, ${fx}, ${cy}, ${cx}, ${sy}, ${sx},
                        (float4)(${reach}), ${zs.load_idx}(plane), ${inv_lam});
float2 value = (float2)(0.0f, 0.0f);
if (a.x != 0.0f || a.y != 0.0f) {  // outside the band the field spectrum is not read
    float2 b = ${phat.load_idx}(${fg}, ${idxs[1]}, ${idxs[2]});
    value = (float2)(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}
${output.store_same}(value);
