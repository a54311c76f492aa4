## Reikna transformation (input of an identity pass before the inverse FFT), a confocal pulse's
## spectral sum with "spectral" storage: for plane (p0 + b), the stored kernel spectra of the n
## frequencies f0 ... f0 + n - 1 times the field spectra held at places 0 ... n - 1 of `phat` and
## the carriers carrier[f, p0 + b] (weight and plane carrier), summed, added to `acc` (the same
## frames as the output) when `accumulate`.
int plane = min(${p0} + (int)${idxs[0]}, ${planes - 1});
float2 value = (float2)(0.0f, 0.0f);
if (${accumulate})
    value = ${acc.load_same};
for (int k = 0; k < ${n}; ++k) {
    float2 a = ${bank.load_idx}((${f0} + k) * ${planes} + plane, ${idxs[1]}, ${idxs[2]});
    float2 b = ${phat.load_idx}(k, ${idxs[1]}, ${idxs[2]});
    float2 c = ${carrier.load_idx}(${f0} + k, plane);
    float2 ab = (float2)(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
    value += (float2)(ab.x * c.x - ab.y * c.y, ab.x * c.y + ab.y * c.x);
}
${output.store_same}(value);
