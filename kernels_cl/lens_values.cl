// Lens values: the OpenCL twin of zpnlos_cl/lenses.py (read its docstring for the table).
// For a lateral offset with r2 = dx^2 + dy^2 (m^2) on a plane at depth z (m), and inv_lam = 1/lambda
// (1/m): zone number M = 2 r2 / (lambda (R + z)), R = sqrt(r2 + z^2) (paper eq. 1, no cancellation).
// Values leave out the plane carrier exp(2 pi i z / lambda), applied per plane on the host side.

// No fused multiply-adds: the NumPy reference forms the zone number with the same float32
// operations (lenses.zone_number_float32), so both quantise the same value.
#pragma OPENCL FP_CONTRACT OFF

// LENS_RSD, LENS_TRIMMED, ... (the lens numbers) are generated from zpnlos_cl.lenses.LENS_KINDS.

// The zone number's two parts, for a float or a float8 alike (lens_quadrant.cl forms eight at
// once, the denominator once for all frequencies): the same operations either way.
#define ZONE_DENOMINATOR(distance, z) fmax((distance) + (z), FLT_MIN)
#define ZONE_NUMBER(r2, inv_lam, denominator) (2.0f * (r2) * (inv_lam) / (denominator))

inline float zone_number(float r2, float z, float inv_lam, float distance)
{
    return ZONE_NUMBER(r2, inv_lam, ZONE_DENOMINATOR(distance, z));
}

// Integer code of a quantised lens: ring parity (FZP, bZP) or phase level (b-bit PZP).
// Zone numbers are never negative, so truncation is floor (and much faster than floor()).
inline int lens_code(int lens, int bits, float zone)
{
    if (lens == LENS_PZP)
        return ((int)(zone * (float)(1 << (bits - 1)))) & ((1 << bits) - 1);
    return ((int)zone) & 1;
}

// Value of a quantised code, as a complex number (x: real, y: imaginary).
inline float2 code_value(int lens, int bits, int code)
{
    if (lens == LENS_FZP)
        return (float2)((float)code, 0.0f);
    if (lens == LENS_BZP)
        return (float2)(2.0f * (float)code - 1.0f, 0.0f);
    float turns = 2.0f * (float)code / (float)(1 << bits);
    return (float2)(cospi(turns), sinpi(turns));
}

// Value of any lens at zone number `zone`, `distance` metres from its focus.
inline float2 zone_value(int lens, int bits, float zone, float distance)
{
    if (lens == LENS_RSD || lens == LENS_TRIMMED) {
        float inv_r = 1.0f / fmax(distance, FLT_MIN);
        return (float2)(cospi(zone) * inv_r, sinpi(zone) * inv_r);
    }
    if (lens == LENS_SZP)
        return (float2)(cospi(zone), 0.0f);
    return code_value(lens, bits, lens_code(lens, bits, zone));
}

// Eight values of a real lens (FZP, bZP, sZP) at once, for lens_quadrant.cl: the real part of
// zone_value on float8, by the same float32 operations (the conversion to int truncates, as the
// cast in lens_code does).
inline float8 real_zone_value8(int lens, float8 zone)
{
    if (lens == LENS_SZP)
        return cospi(zone);
    float8 code = convert_float8(convert_int8(zone) & (int8)(1));
    return lens == LENS_FZP ? code : 2.0f * code - 1.0f;
}

// Value of any lens at offset (dx, dy) metres on the plane at depth z.
inline float2 lens_value(int lens, int bits, float dx, float dy, float z, float inv_lam)
{
    float r2 = dx * dx + dy * dy;
    float distance = sqrt(r2 + z * z);
    return zone_value(lens, bits, zone_number(r2, z, inv_lam, distance), distance);
}
