// Included by the horizon techniques' passes (gtao, bitmask), after they declare
// view_z_buffer, unproject, screen_size and cosine_weighted and include stored_z.glsl: what
// their marches share. Its CPU twin is gl/twin/slice_march.py (acos: gl/slices.py).

const float PI = 3.14159265358979;
const float HALF_PI = 1.57079632679490;

// Abramowitz & Stegun 4.4.46 (gl/slices.py: polynomial_acos), Horner's rule from a7.
float polynomial_acos(float x) {
    float ax = abs(x);
    float poly = -0.0012624911;
    poly = poly * ax + 0.0066700901;
    poly = poly * ax + -0.0170881256;
    poly = poly * ax + 0.0308918810;
    poly = poly * ax + -0.0501743046;
    poly = poly * ax + 0.0889789874;
    poly = poly * ax + -0.2145988016;
    poly = poly * ax + 1.5707963050;
    float r = sqrt(1.0 - ax) * poly;
    return x >= 0.0 ? r : PI - r;
}

// A&S 4.4.45 (gl/slices.py: short_acos), |error| <= 6.7e-5: for angles that only pick
// a bitmask's sectors.
float short_acos(float x) {
    float ax = abs(x);
    float poly = -0.0187293;
    poly = poly * ax + 0.0742610;
    poly = poly * ax + -0.2121144;
    poly = poly * ax + 1.5707288;
    float r = sqrt(1.0 - ax) * poly;
    return x >= 0.0 ? r : PI - r;
}

// sign(theta) times the integral of the slice's weight from 0 to theta, for an angle given
// with its cosine c and sine sn: cosine-weighted (cos g - cos(2 theta - g) + 2 theta sin g)
// / 4 (the paper's eq. 10, one side; times the projected normal's length by the caller),
// with cos(2 theta - g) = (2 c^2 - 1) cos g + 2 c sn sin g; unweighted 1 - c.
float arc_integral(float theta, float c, float sn, float cos_g, float sin_g) {
    float sign_t = theta >= 0.0 ? 1.0 : -1.0;
    float g = cosine_weighted
        ? (cos_g - ((2.0 * c * c - 1.0) * cos_g + 2.0 * c * sn * sin_g) + 2.0 * theta * sin_g)
          * 0.25
        : 1.0 - c;
    return sign_t * g;
}

// How far (in pixels along the unit screen direction `dir`) a step stays on screen: until
// its exact position passes the outermost texel centres, 0.5 to size - 0.5 (so a step
// rounded to a texel centre, or read bilinearly, never leaves the image). One division
// per slice side, where each step would otherwise compare its position four times.
float reach_limit(vec2 dir, vec2 hi, vec2 lo) {
    float tx = dir.x > 0.0 ? hi.x / dir.x : (dir.x < 0.0 ? lo.x / dir.x : 1e30);
    float ty = dir.y > 0.0 ? hi.y / dir.y : (dir.y < 0.0 ? lo.y / dir.y : 1e30);
    return min(tx, ty);
}

// The way e from p to the point one step reads, and the stored z there (``zs``): the step
// at `offset` pixels from the texel centre (rounded to a texel centre with nearest reads;
// bilinear reads at its exact position). Off screen (`inside` false) it reads its own
// texel, harmlessly: the caller does not count it. Nearest: the step is a texel centre,
// so the conversion's truncation is stored_z's floor.
vec3 step_way(vec2 centre, vec2 offset, vec3 p, bool inside, out float zs) {
#if !defined INTERPOLATE
    offset = floor(offset + 0.5);  // to a texel centre
#endif
    vec2 s = centre + offset;
#if defined INTERPOLATE
    zs = stored_z(inside ? s : centre);
#else
    zs = texelFetch(view_z_buffer, ivec2(inside ? s : centre), 0).r;
#endif
    return vec3(-zs * (s.x * unproject.x + unproject.y),
                -zs * (s.y * unproject.z + unproject.w), zs) - p;
}
