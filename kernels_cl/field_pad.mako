## Reikna transformation (input of the field FFT): the phasor field of each frequency placed at
## the origin of the zero-padded FFT frame, so the FFT product is a linear convolution.
float2 value = (float2)(0.0f, 0.0f);
if ((int)${idxs[1]} < ${ny} && (int)${idxs[2]} < ${nx})
    value = ${field.load_idx}(${idxs[0]}, ${idxs[1]}, ${idxs[2]});
${output.store_same}(value);
