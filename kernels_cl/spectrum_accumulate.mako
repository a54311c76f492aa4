## Reikna transformation (output of the forward FFT), a confocal pulse's spectral sum with "fly"
## and "spatial" storage: the kernel spectrum of plane (p0 + b) times the field spectrum held at
## place f of the group `phat` and the frequency's carrier carrier[fc, p0 + b] (its weight and
## plane carrier), added to the sum `acc` of the frequencies before it when `accumulate` (`acc`
## and `spectra` are the same frames: each sample is read and written by one work item).
float2 a = ${input.load_same};
float2 b = ${phat.load_idx}(${f}, ${idxs[1]}, ${idxs[2]});
int plane = min(${p0} + (int)${idxs[0]}, ${planes - 1});
float2 c = ${carrier.load_idx}(${fc}, plane);
float2 ab = (float2)(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
float2 value = (float2)(ab.x * c.x - ab.y * c.y, ab.x * c.y + ab.y * c.x);
if (${accumulate})
    value += ${acc.load_same};
${spectra.store_same}(value);
