## Reikna transformation (input of the forward FFT), "fly" storage: the lens value of FFT-frame
## sample (b, iy, ix) generated where the FFT reads it; no bank exists. Zero outside the kernel's
## (ky, kx) lattice and the lens window (wy, wx samples from offset (wy0, wx0)). With `paired` (real lenses) the frame carries
## two planes, K(p0 + b) + i K(p0 + b + half), split after the FFT by pair_split.mako.
## Uses lens_values.cl.
// lens values: ${lens_values}
int oy = (int)${idxs[1]} - ${cy};
int ox = (int)${idxs[2]} - ${cx};
int inside = (int)${idxs[1]} < ${ky} && (int)${idxs[2]} < ${kx}
             && oy >= ${wy0} && oy < ${wy0 + wy} && ox >= ${wx0} && ox < ${wx0 + wx};
%for part in range(2 if paired else 1):
float2 value${part} = (float2)(0.0f, 0.0f);
if (inside) {
    int plane = min(${p0} + (int)${idxs[0]} + ${part * half}, ${planes - 1});
    value${part} = lens_value(${lens_id}, ${bits}, (float)ox * ${sx}, (float)oy * ${sy},
                              ${zs.load_idx}(plane), ${inv_lam});
}
%endfor
%if paired:
${output.store_same}((float2)(value0.x, value1.x));
%else:
${output.store_same}(value0);
%endif
