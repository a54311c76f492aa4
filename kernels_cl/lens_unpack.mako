## Reikna transformation (input of the forward FFT), "spatial" storage: the lens value of
## FFT-frame sample (b, iy, ix) read from the compact bank (layout of lens_bank.cl) and decoded.
## `bank_format` is the format's name in zpnlos_cl/storage.py (FORMATS). With `paired` (real
## lenses) the frame carries K(p0 + b) + i K(p0 + b + half), as lens_fly.mako. Uses lens_values.cl.
// lens values: ${lens_values}
int oy = (int)${idxs[1]} - ${cy};
int ox = (int)${idxs[2]} - ${cx};
int inside = (int)${idxs[1]} < ${ky} && (int)${idxs[2]} < ${kx}
             && oy >= ${wy0} && oy < ${wy0 + wy} && ox >= ${wx0} && ox < ${wx0 + wx};
%for part in range(2 if paired else 1):
float2 value${part} = (float2)(0.0f, 0.0f);
if (inside) {
    int plane = min(${p0} + (int)${idxs[0]} + ${part * half}, ${planes - 1});
    ulong j = ((ulong)plane * ${wy} + (ulong)(oy - ${wy0})) * ${wx} + (ulong)(ox - ${wx0});
%if bank_format == "complex64":
    value${part} = ${bank.load_idx}(j);
%elif bank_format == "float32":
    value${part} = (float2)(${bank.load_idx}(j), 0.0f);
%elif bank_format == "byte":
    value${part} = code_value(${lens_id}, ${bits}, (int)${bank.load_idx}(j));
%else:
    ulong g = j * ${code_bits};
    ulong byte = g >> 3;
    uint word = (uint)${bank.load_idx}(byte);
    if (byte + 1 < ${n_bytes}UL)
        word |= (uint)${bank.load_idx}(byte + 1) << 8;
    int code = (int)((word >> (uint)(g & 7)) & ${(1 << code_bits) - 1}u);
    value${part} = code_value(${lens_id}, ${bits}, code);
%endif
}
%endfor
%if paired:
${output.store_same}((float2)(value0.x, value1.x));
%else:
${output.store_same}(value0);
%endif
