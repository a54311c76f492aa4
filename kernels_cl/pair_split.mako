## Reikna transformation (output of the forward FFT of paired real lenses): frame b held
## Z = K1 + i K2, K1 of plane p0 + b and K2 of plane p0 + b + half. Real, even kernels centred at
## (cy, cx) have spectra K^ = exp(-i theta) C with C real, theta = 2 pi (my cy / fy + mx cx / fx),
## so exp(i theta) Z^ = C1 + i C2 splits the pair without mirrored indices. Writes
## exp(-i theta) C1 and exp(-i theta) C2 to frames b and b + half of `spectra` (a product with the
## field's spectrum, when wanted, is a further output transformation: spectrum_multiply.mako).
## exp(i theta) is the product of its two factors, read from the tables of `twiddle`
## (sources.pair_twiddle_module: e^{2 pi i my cy / fy} and e^{2 pi i mx cx / fx}).
// twiddle tables: ${twiddle}
float2 z = ${input.load_same};
int my = (int)${idxs[1]}, mx = (int)${idxs[2]};
float2 ty = ${twiddle}y[my], tx = ${twiddle}x[mx];
float c = ty.x * tx.x - ty.y * tx.y, s = ty.x * tx.y + ty.y * tx.x;
float c1 = c * z.x - s * z.y;
float c2 = s * z.x + c * z.y;
float2 q = (float2)(c, -s);
${spectra.store_idx}(${idxs[0]}, my, mx, c1 * q);
${spectra.store_idx}(${idxs[0]} + ${half}, my, mx, c2 * q);
