// Included by the g-buffer pass when FRAMEWORK_GBUFFER is defined: the CS5625 framework's
// g-buffer (Renderer.java). Its targets are RGBA16F; the normal lives in two of their
// channels in Mittring's encoding e = normalize(n.xy) sqrt(0.5 n.z + 0.5) and is decoded
// where it is read (n.z = 2 |e|^2 - 1, n.xy = normalize(e) sqrt(1 - n.z^2)). Each value is
// rounded to a half float toward zero: the examples' GPU wrote them so (the bands their
// floor shows at radius 0.03 come out where they are only so; rounding to nearest puts
// them elsewhere). gl/twin/gbuffer.py is its CPU twin.

// x as a half float (IEEE binary16), rounded toward zero (the largest finite half
// beyond its range, subnormals below 2^-14 on their grid of 2^-24).
float half_toward_zero(float x) {
    float a = abs(x);
    if (a >= 65504.0) {
        return sign(x) * 65504.0;
    }
    if (a < 6.103515625e-05) {
        return sign(x) * (floor(a * 16777216.0) / 16777216.0);
    }
    return uintBitsToFloat(floatBitsToUint(x) & 0xFFFFE000u);  // 10 of 23 mantissa bits
}

vec3 half_toward_zero(vec3 v) {
    return vec3(half_toward_zero(v.x), half_toward_zero(v.y), half_toward_zero(v.z));
}

// A unit normal through the encoding, each of its two values stored as a half float, and
// decoded. Along +-z exactly the encoding has no value (normalize of a zero vector): here
// the limit is written, e = (sqrt(0.5 n.z + 0.5), 0), which decodes to n itself.
vec3 framework_normal(vec3 n) {
    if (dot(n, n) == 0.0) {
        return n;  // a degenerate triangle's zero normal stays zero (unit_normal.glsl)
    }
    float len_xy = length(n.xy);
    vec2 e = (len_xy > 0.0 ? n.xy / len_xy : vec2(1.0, 0.0)) * sqrt(max(0.5 * n.z + 0.5, 0.0));
    e = vec2(half_toward_zero(e.x), half_toward_zero(e.y));
    float z = 2.0 * dot(e, e) - 1.0;
    float len_e = length(e);
    vec2 xy = len_e > 0.0 ? e / len_e * sqrt(max(1.0 - z * z, 0.0)) : vec2(0.0);
    return vec3(xy, z);
}
