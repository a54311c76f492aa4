## Reikna transformation (input of the forward FFT), "fly" storage: the lens value of FFT-frame
## sample (plane, iy, ix) generated where the FFT reads it; no bank exists. Zero outside the
## kernel's (ky, kx) support and the lens window (wy, wx). Uses lens_values.cl.
// lens values: ${lens_values}
int plane = min(${p0} + (int)${idxs[0]}, ${planes - 1});
int oy = (int)${idxs[1]} - ${cy};
int ox = (int)${idxs[2]} - ${cx};
float2 value = (float2)(0.0f, 0.0f);
if ((int)${idxs[1]} < ${ky} && (int)${idxs[2]} < ${kx} && in_window(oy, ox, ${wy}, ${wx}))
    value = lens_value(${lens_id}, ${bits}, (float)ox * ${sx}, (float)oy * ${sy},
                       ${zs.load_idx}(plane), ${inv_lam});
${output.store_same}(value);
