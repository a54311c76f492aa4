## Reikna transformation (output of the forward FFT of paired real lenses): frame b held
## Z = K1 + i K2, K1 of plane p0 + b and K2 of plane p0 + b + half. Real, even kernels centred at
## (cy, cx) have spectra K^ = exp(-i theta) C with C real, theta = 2 pi (my cy / fy + mx cx / fx),
## so exp(i theta) Z^ = C1 + i C2 splits the pair without mirrored indices. Writes
## exp(-i theta) C (times the field spectrum of frequency f, when `with_field`) to frames b and
## b + half of `spectra`.
float2 z = ${input.load_same};
int my = (int)${idxs[1]}, mx = (int)${idxs[2]};
float turns = 2.0f * ((float)((my * ${cy}) % ${fy}) / ${fy}.0f
                      + (float)((mx * ${cx}) % ${fx}) / ${fx}.0f);
float c = cospi(turns), s = sinpi(turns);
float c1 = c * z.x - s * z.y;
float c2 = s * z.x + c * z.y;
%if with_field:
float2 b = ${phat.load_idx}(${f}, my, mx);
float2 q = (float2)(c * b.x + s * b.y, c * b.y - s * b.x);
%else:
float2 q = (float2)(c, -s);
%endif
${spectra.store_idx}(${idxs[0]}, my, mx, c1 * q);
${spectra.store_idx}(${idxs[0]} + ${half}, my, mx, c2 * q);
